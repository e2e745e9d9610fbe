"""Refusals: field violations, bad JSON, 404s, body limits. Every one is the error envelope."""
import base64
import json
import socket

import pytest

import helpers
from helpers import assert_error, busy_job, quick_job

# (what to change in a quick job, the field the violation must name)
VIOLATIONS = [
    ({"frames": 0}, "frames"),
    ({"frames": 10}, "frames"),  # within the model's 15-frame start
    ({"frames": "40"}, "frames"),
    ({"frames": 40.5}, "frames"),
    ({"frames": 4001}, "frames"),
    ({"samples": 0}, "samples"),
    ({"samples": 17}, "samples"),
    ({"seed": "abc"}, "seed"),
    ({"seed": -1}, "seed"),
    ({"seed": "18446744073709551616"}, "seed"),
    ({"mode": "fast"}, "mode"),
    ({"mode": 3}, "mode"),
    ({"prompt": ""}, "prompt"),
    ({"prompt": "x" * 1001}, "prompt"),
    ({"prompt": 7}, "prompt"),
    ({"guidance": 21}, "guidance"),
    ({"object": {"library": "no-such-object"}}, "object.library"),
    ({"object": {"library": "mug", "meshId": "abc"}}, "object"),
    ({"object": {"library": "mug", "mesh": {"format": "obj", "data": ""}}}, "object"),
    ({"object": {}}, "object"),
    ({"object": "mug"}, "object"),
    ({"object": {"meshId": "0123456789abcdef-obj"}}, "object.meshId"),
    ({"object": {"mesh": {"format": "obj", "data": "!!!not base64!!!"}}}, "object.mesh.data"),
    ({"object": {"mesh": {"format": "xyz", "data": "AAAA"}}}, "object.mesh.format"),
    ({"object": {"mesh": {"data": "AAAA"}}}, "object.mesh.format"),
    ({"object": {"mesh": {"format": "obj", "data": base64.b64encode(b"this is no mesh").decode()}}}, "object.mesh.data"),
    ({"goals": [{"frame": 40, "translation": [0, 0, 0]}]}, "goals[0].frame"),
    ({"goals": [{"frame": -1, "translation": [0, 0, 0]}]}, "goals[0].frame"),
    ({"goals": [{"frame": 20, "translation": [0, 0]}]}, "goals[0].translation"),
    ({"goals": [{"frame": 20, "translation": [0, 0, 0], "quaternion": [0, 0, 0, 0]}]}, "goals[0].quaternion"),
    ({"goals": {"frame": 20}}, "goals"),
    ({"dno": {"steps": [2, 0]}}, "dno.steps[1]"),
    ({"dno": {"steps": [2, "two"]}}, "dno.steps[1]"),
    ({"dno": {"steps": [2, 5001]}}, "dno.steps[1]"),
    ({"dno": {"steps": [2]}}, "dno.steps"),
    ({"dno": {"contactCandidates": 0}}, "dno.contactCandidates"),
    ({"dno": {"lr": [0.1, -1]}}, "dno.lr[1]"),
    ({"dno": {"frobnicate": 1}}, "dno.frobnicate"),
    ({"scene": {"frobnicate": 1}}, "scene.frobnicate"),
    ({"tableHeight": 9}, "tableHeight"),
    ({"keepPhases": "yes"}, "keepPhases"),
    ({"threads": 2}, "threads"),  # not part of the service's body
    ({"unknownKey": 1}, "unknownKey"),
    ({"requestId": 5}, "requestId"),
    ({"requestId": "x" * 129}, "requestId"),
]


@pytest.fixture
def one_server(server):
    return server("--queue-capacity", "0")  # a body that is valid after all is refused, never run


def refusal_problems(s, cases, expect):
    """Runs every case; the list of those whose answer is not the expected refusal (empty: all good)."""
    problems = []
    for case in cases:
        try:
            expect(s, case)
        except AssertionError as e:
            problems.append(f"{case!r}: {e}")
    return problems


def test_field_violations_name_the_field(one_server):
    """Each invalid field -> 400 INVALID_ARGUMENT with a google.rpc.BadRequest violation naming it."""
    def expect(s, case):
        change, field = case
        body = quick_job()
        body.update(change)
        assert_error(s.post("/v1/jobs", json=body), 400, "INVALID_ARGUMENT", field)

    problems = refusal_problems(one_server, VIOLATIONS, expect)
    assert not problems, "\n".join(problems)


def test_missing_required_fields(one_server):
    """A body without prompt and object names both."""
    err = assert_error(one_server.post("/v1/jobs", json={"frames": 40}), 400, "INVALID_ARGUMENT", "prompt")
    assert "object" in [v["field"] for v in helpers.violations_of(err)]


BAD_JSON = [b"{", b"{\"prompt\": }", b"", b"nul", b"{\"a\":1,}", b"\xff\xfe{}", b"{\"frames\": 1e400}",
            b"{\"prompt\": \"\xc3\x28\"}", b"{\"prompt\": \"\\udc80\"}", b"{} {}", b"{\"a\": NaN}"]
NOT_OBJECTS = [b"[]", b"[1, 2]", b"\"job\"", b"42", b"null", b"true"]


def test_bad_json_is_invalid_json(one_server):
    """A body that is not JSON, or JSON but not an object -> 400 INVALID_JSON."""
    def expect(s, body):
        r = s.post("/v1/jobs", data=body, headers={"Content-Type": "application/json"})
        assert_error(r, 400, "INVALID_JSON")

    problems = refusal_problems(one_server, BAD_JSON + NOT_OBJECTS, expect)
    assert not problems, "\n".join(problems)


def test_unknown_job_is_404(one_server):
    """A well-formed id of no job -> 404 JOB_NOT_FOUND on every job route."""
    s = one_server
    missing = "a" * 26
    for method, path in [("GET", f"/v1/jobs/{missing}"), ("POST", f"/v1/jobs/{missing}:cancel"),
                         ("DELETE", f"/v1/jobs/{missing}"), ("GET", f"/v1/jobs/{missing}:wait"),
                         ("GET", f"/v1/jobs/{missing}:streamEvents"), ("GET", f"/v1/jobs/{missing}/samples/0.glb"),
                         ("GET", f"/v1/jobs/{missing}/losses.csv")]:
        assert_error(s.request(method, path), 404, "JOB_NOT_FOUND")
    assert_error(s.get("/v1/meshes/0123456789abcdef-obj"), 404, "MESH_NOT_FOUND")


def test_malformed_job_id_is_404(one_server):
    """An id outside [a-z0-9-]{2,64} -> 404 with the envelope (the router's NOT_FOUND or JOB_NOT_FOUND)."""
    def expect(s, job_id):
        r = s.get(f"/v1/jobs/{job_id}")
        assert r.status_code == 404, r.status_code
        err = helpers.check_envelope(404, r.headers["Content-Type"], r.json())
        assert helpers.reason_of(err) in ("NOT_FOUND", "JOB_NOT_FOUND"), err

    ids = ["UPPERCASE", "a", "-abc", "abc.def", "a" * 65, "%2e%2e", "abc_def", "..", "a%2Fb"]
    problems = refusal_problems(one_server, ids, expect)
    assert not problems, "\n".join(problems)


def test_unknown_route_is_404_envelope(one_server):
    """A path no route matches -> httplib's 404, with the envelope (reason NOT_FOUND) naming the path."""
    def expect(s, case):
        method, path = case
        err = assert_error(s.request(method, path), 404, "NOT_FOUND")
        assert path in err["message"], err

    routes = [("GET", "/v1/nothing"), ("GET", "/no-such-page.html"), ("DELETE", "/v1/info"), ("GET", "/v1/jobs/abc:frobnicate"),
              ("GET", "/v1/jobs/abc/samples/x.obj"), ("POST", "/v1/nothing"), ("GET", "/v2/jobs")]
    problems = refusal_problems(one_server, routes, expect)
    assert not problems, "\n".join(problems)


def test_results_of_unfinished_job_are_refused(server):
    """samples/losses of a QUEUED or RUNNING job -> 400 JOB_NOT_SUCCEEDED."""
    s = server("--workers", "1")
    running = s.create(busy_job())["id"]
    queued = s.create(quick_job())["id"]
    s.wait_state(running, "RUNNING")
    for job_id in (running, queued):
        for path in ("samples/0.json", "samples/0.glb", "losses.csv"):
            assert_error(s.get(f"/v1/jobs/{job_id}/{path}"), 400, "JOB_NOT_SUCCEEDED")
    s.cancel(queued)
    s.cancel(running)


def test_missing_sample_is_404(server):
    """A SUCCEEDED job's sample k beyond its samples -> 404 RESULT_NOT_FOUND."""
    s = server()
    job = s.wait(s.create(quick_job())["id"])
    assert_error(s.get(f"/v1/jobs/{job['id']}/samples/1.json"), 404, "RESULT_NOT_FOUND")


def test_bad_wait_timeout(server):
    """:wait?timeout=soon -> 400 naming timeout."""
    s = server()
    job = s.wait(s.create(quick_job())["id"])
    assert_error(s.get(f"/v1/jobs/{job['id']}:wait", params={"timeout": "soon"}), 400, "INVALID_ARGUMENT", "timeout")


def test_chunked_body_is_refused_and_the_server_lives(server):
    """POST with Transfer-Encoding: chunked -> 411 LENGTH_REQUIRED; the server answers after."""
    s = server()
    body = json.dumps(quick_job()).encode()
    data = (b"POST /v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
            b"Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n"
            + f"{len(body):x}\r\n".encode() + body + b"\r\n0\r\n\r\n")
    r = s.raw(data)
    assert r.status == 411, (r.status, r.body)
    err = helpers.check_envelope(411, r.headers["content-type"], r.json())
    assert helpers.reason_of(err) == "LENGTH_REQUIRED"
    # requests sends a generator body chunked too.
    r2 = s.post("/v1/jobs", data=iter([body]), headers={"Content-Type": "application/json"})
    assert_error(r2, 411, "LENGTH_REQUIRED")
    assert s.get("/healthz").status_code == 200
    assert s.get("/v1/jobs").json()["jobs"] == []  # nothing was accepted


def test_post_without_content_length_is_411(server):
    """A POST with neither Content-Length nor chunked -> 411 LENGTH_REQUIRED."""
    s = server()
    r = s.raw(b"POST /v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
    assert r.status == 411
    assert helpers.reason_of(helpers.check_envelope(411, r.headers["content-type"], r.json())) == "LENGTH_REQUIRED"


def test_body_over_the_limit_is_413(server):
    """Content-Length above --max-body-bytes -> 413 PAYLOAD_TOO_LARGE before the body is read."""
    s = server("--max-body-bytes", "1000")
    r = s.raw(b"POST /v1/jobs HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
              b"Content-Length: 5000\r\nConnection: close\r\n\r\n")
    assert r.status == 413, (r.status, r.body)
    err = helpers.check_envelope(413, r.headers["content-type"], r.json())
    assert helpers.reason_of(err) == "PAYLOAD_TOO_LARGE" and "1000" in err["message"]
    big = json.dumps(quick_job(prompt="p" * 999)).encode()
    assert len(big) > 1000
    r = s.raw(b"POST /v1/meshes?format=obj HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: "
              + str(len(big)).encode() + b"\r\nConnection: close\r\n\r\n" + big)
    assert r.status == 413
    # At the limit it is read (and refused for what it says).
    ok = json.dumps(quick_job(frames=0)).encode().ljust(1000)
    assert_error(s.post("/v1/jobs", data=ok, headers={"Content-Type": "application/json"}), 400, "INVALID_ARGUMENT", "frames")
    assert s.get("/healthz").status_code == 200


def test_mesh_over_the_mesh_limit_is_413(server):
    """An upload above --max-mesh-bytes (but within the body limit) -> 413 MESH_TOO_LARGE."""
    s = server("--max-mesh-bytes", "100")
    r = s.post("/v1/meshes", params={"format": "obj"}, data=helpers.obj_bytes())
    assert_error(r, 413, "MESH_TOO_LARGE")


def test_deeply_nested_body_is_refused(server):
    """10000 nested arrays in a field -> 400 INVALID_JSON (the depth limit); /healthz answers after."""
    s = server("--queue-capacity", "0")
    body = '{"prompt": ' + "[" * 10000 + "]" * 10000 + ', "object": {"library": "mug"}}'
    err = assert_error(s.post("/v1/jobs", data=body, headers={"Content-Type": "application/json"}), 400, "INVALID_JSON")
    assert "deeper" in err["message"]
    assert s.get("/healthz").status_code == 200


def test_very_deeply_nested_body_does_not_crash(server):
    """100000 nested arrays under an unknown key (a 200 KB body) -> 400, and the server still runs.
    (Before the depth limit this overflowed the HTTP thread's stack in json::dump: SIGSEGV.)"""
    s = server("--queue-capacity", "0")
    for body in ('{"x": ' + "[" * 100000 + "]" * 100000 + "}", '{"x": ' + '{"a":' * 100000 + "1" + "}" * 100001):
        try:
            r = s.post("/v1/jobs", data=body, headers={"Content-Type": "application/json"})
            status = r.status_code
        except Exception as e:  # the connection dies with the process
            status = repr(e)
        assert s.alive(), f"the server died: {s.proc.returncode}"
        assert status == 400, status
    # Nesting within the limit is still read (and judged by its fields).
    ok = helpers.quick_job(scene={"table": {"center": [0, 0]}}, frames=0)
    assert_error(s.post("/v1/jobs", json=ok), 400, "INVALID_ARGUMENT", "frames")


def test_large_form_typed_body_says_what_to_send(server):
    """A body over 8 KiB typed application/x-www-form-urlencoded (curl -d's default), which httplib caps
    at 8 KiB, gets 415 saying which Content-Type to send; typed as the mesh it is read."""
    s = server()
    # The same box with a long comment: a valid 20 KB OBJ.
    mesh = b"# " + b"x" * 20000 + b"\n" + helpers.obj_bytes()
    r = s.post("/v1/meshes", params={"format": "obj"}, data=mesh,
               headers={"Content-Type": "application/x-www-form-urlencoded"})
    err = assert_error(r, 415, "UNSUPPORTED_MEDIA_TYPE")
    assert "Content-Type" in err["message"], err
    r = s.post("/v1/meshes", params={"format": "obj"}, data=mesh, headers={"Content-Type": "model/obj"})
    assert r.status_code == 200, (r.status_code, r.text[:300])


def test_range_header_leaves_errors_whole(server):
    """A Range header on requests that fail -> the whole error envelope, no Content-Range (httplib
    0.11.4 cut them: a 404 of 2 bytes)."""
    s = server()
    job = s.create(quick_job())["id"]
    for r, status, reason in [(s.get("/v1/jobs/" + "a" * 26, headers={"Range": "bytes=0-1"}), 404, "JOB_NOT_FOUND"),
                              (s.get("/nope", headers={"Range": "bytes=0-1"}), 404, "NOT_FOUND"),
                              (s.get(f"/v1/jobs/{job}/samples/9.glb", headers={"Range": "bytes=0-1"}), None, None)]:
        assert "Content-Range" not in r.headers and r.status_code >= 400, (r.status_code, r.headers)
        if status:
            assert_error(r, status, reason)
        else:
            helpers.check_envelope(r.status_code, r.headers["Content-Type"], r.json())


def test_range_of_a_result(server):
    """Range on a result file -> 206 with exactly those bytes, or 200 with the whole file."""
    s = server()
    job = s.wait(s.create(quick_job())["id"])
    uri = job["result"]["samples"][0]["glbUri"]
    whole = s.download(uri)
    part = s.get(uri, headers={"Range": "bytes=0-11"})
    if part.status_code == 206:
        assert part.content == whole[:12] and part.headers["Content-Range"] == f"bytes 0-11/{len(whole)}"
    else:
        assert part.status_code == 200 and part.content == whole, (part.status_code, len(part.content))


def test_chunked_patch_is_refused_before_its_body(server):
    """PATCH with a chunked body is answered (4xx) without waiting for the whole body."""
    s = server("--max-body-bytes", "1000")
    with socket.create_connection((s.host, s.port), timeout=3) as sock:
        sock.sendall(b"PATCH /v1/info HTTP/1.1\r\nHost: 127.0.0.1\r\nTransfer-Encoding: chunked\r\n\r\n"
                     b"400\r\n" + b"x" * 1024 + b"\r\n")
        try:
            first = sock.recv(200)
        except socket.timeout:
            first = b""
    assert first.startswith(b"HTTP/1.1 4"), first
    assert s.get("/healthz").status_code == 200
