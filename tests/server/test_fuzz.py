"""A seeded random run of malformed requests: every answer is a JSON 4xx envelope, never a 5xx or a
dropped connection, and the server still answers after."""
import base64
import json
import random
import time

import helpers

SEED = 20261223
COUNT = 2000

FIELDS = ["prompt", "object", "scene", "tableHeight", "goals", "frames", "samples", "seed", "mode", "guidance",
          "dno", "keepPhases", "requestId"]


def random_value(rng, depth=0):
    kind = rng.randrange(14 if depth < 3 else 10)
    if kind == 0:
        return rng.choice([0, -1, 1, 2 ** 31, 2 ** 63 - 1, 2 ** 63, 2 ** 64, -(2 ** 63), 10 ** 30, -10 ** 30])
    if kind == 1:
        return rng.choice([0.5, -0.0, 1e308, -1e308, 5e-324, 3.14159, 1e-9])
    if kind == 2:
        return "".join(rng.choice("abc xyz0129_-.\u00e9\u4e2d\U0001f600\"\\/\n\t") for _ in range(rng.randrange(0, 40)))
    if kind == 3:
        return rng.choice([True, False, None])
    if kind == 4:
        return "x" * rng.choice([0, 1, 1000, 1001, 5000])
    if kind == 5:
        return rng.choice(["hoidini", "inference_only", "fast", "", "HOIDINI", "mug", "auto"])
    if kind == 6:
        return [rng.randrange(-5, 5000) for _ in range(rng.randrange(0, 4))]
    if kind == 7:
        return rng.choice(["40", "-3", "abc", "1e3", "0x10", " 7", "18446744073709551615", "18446744073709551616"])
    if kind == 8:
        return {}
    if kind == 9:
        return []
    if kind == 10:
        return [random_value(rng, depth + 1) for _ in range(rng.randrange(1, 4))]
    if kind == 11:
        return {rng.choice(FIELDS + ["library", "meshId", "mesh", "steps", "frame", "x"]): random_value(rng, depth + 1)
                for _ in range(rng.randrange(1, 4))}
    if kind == 12:
        n = rng.choice([10, 100, 1000, 10000])
        return json.loads("[" * n + "]" * n) if n <= 100 else None  # deep ones are written as text below
    return {"library": random_value(rng, depth + 1)}


def mutated_job(rng):
    """A quick job with one to four fields made wrong (or extra); the server may still find it valid."""
    body = helpers.quick_job()
    for _ in range(rng.randrange(1, 5)):
        op = rng.randrange(6)
        key = rng.choice(FIELDS)
        if op == 0:
            body.pop(key, None)
        elif op == 1:
            body[rng.choice(["foo", "Frames", "frames ", "", "\u00e9", "threads", "start"])] = random_value(rng)
        elif op == 2:
            body["object"] = {"mesh": {"format": rng.choice(["obj", "stl", "ply", "glb", "off", "xyz"]),
                                       "data": bad_base64(rng)}}
        elif op == 3:
            body["dno"] = {rng.choice(["steps", "lr", "cgScale", "contactRefit", "graspRefine", "contactCandidates",
                                       "objectRest", "other"]): random_value(rng)}
        elif op == 4:
            body["goals"] = [{"frame": random_value(rng), "translation": random_value(rng)}]
        else:
            body[key] = random_value(rng)
    return body


def bad_base64(rng):
    k = rng.randrange(6)
    if k == 0:
        return "".join(rng.choice("!@#$%^&*()<>?~`") for _ in range(rng.randrange(1, 30)))
    if k == 1:
        return base64.b64encode(rng.randbytes(rng.randrange(1, 300))).decode()  # garbage bytes, valid base64
    if k == 2:
        return base64.b64encode(b"v 0 0 0\nf 1 1 1\n").decode()[:-1]  # bad padding
    if k == 3:
        return "====" * rng.randrange(1, 5)
    if k == 4:
        return base64.b64encode(b"solid x\nendsolid x\n").decode()
    return "QUFB\nQUFB"


def deep_text(rng):
    n = rng.choice([1000, 10000])
    opener, closer = rng.choice([("[", "]"), ('{"a":', "}")])
    inner = opener * n + "1" + closer * n
    return '{"prompt": ' + inner + ', "object": {"library": "mug"}}'


def invalid_json(rng):
    good = json.dumps(helpers.quick_job()).encode()
    k = rng.randrange(9)
    if k == 0:
        return good[: rng.randrange(0, len(good))]
    if k == 1:
        return rng.randbytes(rng.randrange(1, 200))
    if k == 2:  # invalid UTF-8 inside the prompt
        return good.replace(b"pick up", rng.choice([b"\xff\xfe", b"\xc3\x28", b"\xed\xa0\x80", b"\xf8\x88\x80\x80\x80",
                                                    b"\xe2\x82", b"\x80"]))
    if k == 3:
        return b"\xef\xbb\xbf" + good
    if k == 4:
        return good.replace(b'"frames": 40', b'"frames": NaN')
    if k == 5:
        return good + b"," + good
    if k == 6:
        return good.replace(b"}", b",}", 1)
    if k == 7:
        return b'{"prompt": "a\\u' + rng.choice([b"d800", b"zzzz", b"dc00\\ud800", b"12"]) + b'"}'
    return rng.choice([b"[]", b"1", b'"x"', b"null", b"  ", b"{}" * 3])


ODD_HEADERS = [
    (b"Content-Type", b"text/plain"), (b"Content-Type", b"application/json; charset=latin1"),
    (b"Content-Type", b"multipart/form-data; boundary=zzz"), (b"Content-Type", b"multipart/form-data"),
    (b"X-Request-Id", b"\x01\x02bad"), (b"X-Request-Id", b"r" * 500), (b"Authorization", b"Bearer \xff\xfe"),
    (b"Idempotency-Key", b"key with spaces"), (b"Idempotency-Key", b"k" * 200), (b"Last-Event-ID", b"-1"),
    (b"Accept-Encoding", b"gzip"), (b"Accept-Encoding", b"deflate"), (b"Origin", b"http://evil.example"), (b"X-Api-Key", b""),
    (b"Expect", b"100-continue"), (b"Content-Encoding", b"gzip"),
    (b"Cookie", b"a=b"), (b"Host", b""), (b"Content-Language", b"\xc3\x28"),
]
# Not here: Range (test_errors.py has its bug), and bodies without a length on PATCH (test_errors.py too).


def build(rng, port):
    """(description, raw request bytes) of one malformed request."""
    headers = [(b"Host", f"127.0.0.1:{port}".encode()), (b"Connection", b"close")]
    for _ in range(rng.randrange(0, 3)):
        headers.append(rng.choice(ODD_HEADERS))
    kind = rng.randrange(10)
    method, path, body = b"POST", b"/v1/jobs", None
    if kind <= 3:
        body = json.dumps(mutated_job(rng), ensure_ascii=rng.random() < 0.5).encode()
    elif kind == 4:
        body = invalid_json(rng)
    elif kind == 5:
        body = deep_text(rng).encode()
    elif kind == 6:
        path = b"/v1/meshes?format=" + rng.choice([b"obj", b"stl", b"ply", b"glb", b"gltf", b"off", b"", b"exe"])
        body = rng.choice([rng.randbytes(rng.randrange(1, 400)), b"", b"v nan 0 0\nv 0 1 0\nv 1 0 0\nf 1 2 3\n",
                           b"solid\nfacet normal 0 0 0\nendsolid\n", b'{"asset": {"version": "2.0"}}',
                           b"glTF\x02\x00\x00\x00" + rng.randbytes(30), b"ply\nformat ascii 1.0\nend_header\n"])
    elif kind == 7:
        method = rng.choice([b"GET", b"DELETE", b"POST"])
        ident = rng.choice([b"a" * 26, b"zz", b"0" * 64, b"x-y-z", b"AAAA", b"a" * 65, b"..", b"%00", b"a%2fb"])
        suffix = rng.choice([b"", b":cancel", b":wait?timeout=zz", b":streamEvents", b"/samples/0.glb",
                             b"/samples/99999.json", b"/losses.csv", b":nope", b"/samples/-1.json"])
        path = b"/v1/jobs/" + ident + suffix
        body = b"" if method == b"POST" else None
    elif kind == 8:
        method = b"GET"
        path = rng.choice([b"/v1/jobs?pageSize=" + str(rng.choice([rng.randrange(-10 ** 6, 0), rng.randrange(10 ** 7, 10 ** 12)])).encode(),
                           b"/v1/jobs?pageSize=1e3", b"/v1/jobs?filter=state%3Dnope", b"/v1/jobs?pageToken=zz",
                           b"/v1/meshes/" + rng.choice([b"zz", b"AA", b"0" * 70, b"..%2f.."]), b"/v2/x",
                           b"/v1/jobs?filter=" + bytes(rng.randrange(0x21, 0x7f) for _ in range(10))])
    else:
        method = rng.choice([b"PUT", b"PATCH", b"POST"])
        path = rng.choice([b"/v1/jobs", b"/v1/info", b"/healthz", b"/v1/jobs/" + b"a" * 26])
        body = rng.choice([b"", b"{}"]) if method != b"POST" else b"{}"
        if method == b"POST" and path != b"/v1/jobs":
            body = b"x"
    head = method + b" " + path + b" HTTP/1.1\r\n"
    for k, v in headers:
        head += k + b": " + v + b"\r\n"
    if body is not None:
        head += b"Content-Length: " + str(len(body)).encode() + b"\r\n"
    return f"{method.decode()} {path[:80]!r} ({len(body or b'')} bytes)", head + b"\r\n" + (body or b"")


def test_malformed_requests_get_4xx_envelopes(server):
    """~2000 seeded malformed requests: each answer is a 4xx JSON error envelope; the server lives."""
    s = server("--queue-capacity", "0", "--max-body-bytes", "1000000")  # a valid body is refused 429, never run
    rng = random.Random(SEED)
    problems, statuses = [], {}
    t0 = time.monotonic()
    for i in range(COUNT):
        what, data = build(rng, s.port)
        try:
            r = s.raw(data, timeout=10)
        except Exception as e:  # noqa: BLE001 - a dropped connection is a finding
            problems.append(f"#{i} {what}: no answer ({e!r}); server alive: {s.alive()}")
            if not s.alive():
                break
            continue
        statuses[r.status] = statuses.get(r.status, 0) + 1
        try:
            assert 400 <= r.status < 500, f"status {r.status}"
            helpers.check_envelope(r.status, r.headers.get("content-type", ""), json.loads(r.body))
        except (AssertionError, ValueError) as e:
            problems.append(f"#{i} {what}: {e}; body {r.body[:200]!r}")
    elapsed = time.monotonic() - t0
    print(f"\nfuzz: {COUNT} requests in {elapsed:.1f} s, statuses {dict(sorted(statuses.items()))}")
    assert not problems, f"{len(problems)} problems:\n" + "\n".join(problems[:30])
    assert s.get("/healthz", timeout=2).status_code == 200
    assert s.get("/v1/info", timeout=2).json()["ready"] is True
    assert s.get("/v1/jobs").json()["jobs"] == []  # nothing was accepted
    assert elapsed < 60
