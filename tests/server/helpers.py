"""Helpers of the hoidini-server suite: the server process, HTTP calls with timeouts, an SSE reader,
the error envelope's checks, quick job bodies and small meshes. Loopback only.
"""
import copy
import http.client
import json
import os
import pathlib
import selectors
import signal
import socket
import struct
import subprocess
import time
import zlib

import pytest
import requests

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parent.parent
SERVER = os.environ.get("HOIDINI_SERVER") or str((HERE / "../../build/bin/hoidini-server").resolve())
CLI = os.environ.get("HOIDINI_CLI") or str((HERE / "../../build/bin/hoidini").resolve())
NODE_VALIDATOR = REPO / "tests/js/validate_glb.mjs"

# Every deadline of the suite is multiplied by $HOIDINI_TEST_TIME_SCALE (scripts/tsan-server sets it:
# a ThreadSanitizer build runs about 13 times slower).
TIME_SCALE = float(os.environ.get("HOIDINI_TEST_TIME_SCALE", "1"))
HTTP_TIMEOUT = 10 * TIME_SCALE  # seconds, every HTTP call unless told otherwise
# Jobs keep to one OpenMP thread when $OMP_NUM_THREADS is 1 (scripts/tsan-server: libgomp is not
# instrumented, so ThreadSanitizer reads every parallel region's end as a race).
ONE_THREAD = os.environ.get("OMP_NUM_THREADS") == "1"
TERMINAL = {"SUCCEEDED", "FAILED", "CANCELLED"}

# Every JSON answer the suite saw: (method, path, status, body); SSE events as ("SSE", path, event, data).
RESPONSES = []
_PROCESSES = []  # every process a test started (ServerProcess or Popen), stopped after each test


# ---- job bodies: quick ones only (a default job takes minutes) ----

def quick_job(**overrides):
    """inference_only at 40 frames: about half a second on one thread."""
    body = {"prompt": "pick up the mug", "object": {"library": "mug"}, "mode": "inference_only",
            "frames": 40, "seed": "3"}
    body.update(overrides)
    return body


def dno_job(steps=(2, 2), frames=20, **overrides):
    """The full DNO pipeline with a few steps: a few seconds on one thread."""
    body = {"prompt": "pick up the mug", "object": {"library": "mug"}, "frames": frames, "seed": "3",
            "dno": {"steps": list(steps), "graspRefine": 0, "contactCandidates": 1}}
    body.update(overrides)
    return body


def busy_job(**overrides):
    """A job that keeps a worker busy for minutes; tests always cancel it."""
    return dno_job(steps=(200, 200), frames=60, **overrides)


# ---- processes ----

def register(proc):
    _PROCESSES.append(proc)
    return proc


def terminate(popen, wait_s=10):
    """SIGTERM, wait, then SIGKILL; returns the exit code."""
    if popen.poll() is None:
        popen.send_signal(signal.SIGTERM)
        try:
            popen.wait(wait_s)
        except subprocess.TimeoutExpired:
            popen.kill()
            popen.wait(10)
    return popen.returncode


def stop_all():
    while _PROCESSES:
        p = _PROCESSES.pop()
        if isinstance(p, ServerProcess):
            p.stop()
        else:
            terminate(p)


class ServerFailed(Exception):
    pass


class ServerProcess:
    """One hoidini-server: `--port 0 --data-dir DIR --threads-per-job 1` plus the given flags."""

    _count = 0

    def __init__(self, data_dir, flags=(), env=None, log_dir=None, prefix=()):
        ServerProcess._count += 1
        self.data_dir = pathlib.Path(data_dir)
        self.flags = [str(f) for f in flags]
        self.prefix = [str(p) for p in prefix]  # a command that execs the server (test_full_disk.py)
        if env is None:  # the caller's environment, less a key that would turn authentication on
            env = {k: v for k, v in os.environ.items() if k != "HOIDINI_API_KEY"}
        self.env = dict(env)
        log_dir = pathlib.Path(log_dir or self.data_dir.parent)
        self.stderr_path = log_dir / f"server{ServerProcess._count}.stderr"
        self.proc = None
        self.host = self.port = None

    @property
    def argv(self):
        return [*self.prefix, SERVER, "--port", "0", "--data-dir", str(self.data_dir), "--threads-per-job", "1",
                *self.flags]

    @property
    def base(self):
        return f"http://{self.host}:{self.port}"

    def stderr(self):
        try:
            return self.stderr_path.read_text(errors="replace")
        except FileNotFoundError:
            return ""

    def start(self, wait_ready=True, timeout=60):
        """Starts it, reads `listening on http://HOST:PORT`, then polls /readyz until 200."""
        if not pathlib.Path(SERVER).is_file():
            pytest.fail(f"hoidini-server not found at {SERVER} (set HOIDINI_SERVER)")
        self._stderr_file = open(self.stderr_path, "ab")
        self.proc = subprocess.Popen(self.argv, stdout=subprocess.PIPE, stderr=self._stderr_file,
                                     stdin=subprocess.DEVNULL, env=self.env, bufsize=0)
        register(self)
        line = self._read_stdout_line(deadline=time.monotonic() + timeout * TIME_SCALE)
        prefix = "listening on http://"
        if not line.startswith(prefix):
            self.fail(f"unexpected first line {line!r}")
        self.host, port = line[len(prefix):].rsplit(":", 1)
        self.port = int(port)
        assert self.host in ("127.0.0.1", "localhost", "::1"), f"not loopback: {self.host}"
        if wait_ready:
            self.wait_ready(timeout)
        return self

    def _read_stdout_line(self, deadline):
        buf = b""
        with selectors.DefaultSelector() as sel:
            sel.register(self.proc.stdout, selectors.EVENT_READ)
            while b"\n" not in buf:
                left = deadline - time.monotonic()
                if left <= 0:
                    self.fail("no 'listening on' line in time")
                if sel.select(min(left, 0.2)):
                    chunk = os.read(self.proc.stdout.fileno(), 4096)
                    if not chunk:
                        self.proc.wait(5)
                        self.fail("exited before listening")
                    buf += chunk
                elif self.proc.poll() is not None:
                    self.fail("exited before listening")
        return buf.split(b"\n", 1)[0].decode()

    def fail(self, why):
        rc = self.proc.poll() if self.proc else None
        pytest.fail(f"hoidini-server {why} (exit code {rc}); argv {self.argv}\nstderr:\n{self.stderr()[-4000:]}")

    def wait_ready(self, timeout=60):
        deadline = time.monotonic() + timeout * TIME_SCALE
        while True:
            if self.proc.poll() is not None:
                self.fail("died before it was ready")
            try:
                if requests.get(self.base + "/readyz", timeout=2).status_code == 200:
                    return
            except requests.RequestException:
                pass
            if time.monotonic() > deadline:
                self.fail(f"not ready within {timeout} s")
            time.sleep(0.05)

    def alive(self):
        return self.proc is not None and self.proc.poll() is None

    def signal(self, sig):
        self.proc.send_signal(sig)

    def wait_exit(self, timeout):
        try:
            return self.proc.wait(timeout * TIME_SCALE)
        except subprocess.TimeoutExpired:
            self.fail(f"did not exit within {timeout * TIME_SCALE} s")

    def stop(self):
        """SIGTERM, wait(10), SIGKILL; returns the exit code."""
        if self.proc is None:
            return None
        rc = terminate(self.proc)
        self._close()
        return rc

    def kill9(self):
        self.proc.kill()
        self.proc.wait(10)
        self._close()
        return self.proc.returncode

    def _close(self):
        if self.proc.stdout:
            self.proc.stdout.close()
        if not self._stderr_file.closed:
            self._stderr_file.close()

    # ---- HTTP ----

    def request(self, method, path, timeout=HTTP_TIMEOUT, **kw):
        r = requests.request(method, self.base + path, timeout=timeout, **kw)
        record(method, path, r)
        return r

    def get(self, path, **kw):
        return self.request("GET", path, **kw)

    def post(self, path, **kw):
        return self.request("POST", path, **kw)

    def delete(self, path, **kw):
        return self.request("DELETE", path, **kw)

    def create(self, body, **kw):
        """POST /v1/jobs, expecting 200; the job."""
        r = self.post("/v1/jobs", json=body, **kw)
        assert r.status_code == 200, r.text
        return r.json()

    def job(self, job_id, **kw):
        r = self.get(f"/v1/jobs/{job_id}", **kw)
        assert r.status_code == 200, r.text
        return r.json()

    def wait(self, job_id, timeout=60, **kw):
        """Long-polls :wait until the job is terminal; the job."""
        timeout *= TIME_SCALE
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            r = self.get(f"/v1/jobs/{job_id}:wait", params={"timeout": f"{max(0.0, min(left, 30)):.1f}s"},
                         timeout=HTTP_TIMEOUT + 31, **kw)
            assert r.status_code == 200, r.text
            job = r.json()
            if job["done"]:
                return job
            if left <= 0:
                pytest.fail(f"job {job_id} still {job['state']} after {timeout} s")

    def wait_state(self, job_id, states, timeout=30, **kw):
        """Polls GET until the job's state is one of `states`; the job."""
        timeout *= TIME_SCALE
        states = {states} if isinstance(states, str) else set(states)
        deadline = time.monotonic() + timeout
        while True:
            job = self.job(job_id, **kw)
            if job["state"] in states:
                return job
            if time.monotonic() > deadline:
                pytest.fail(f"job {job_id} is {job['state']}, not {states}, after {timeout} s")
            time.sleep(0.02)

    def cancel(self, job_id, **kw):
        r = self.post(f"/v1/jobs/{job_id}:cancel", **kw)
        assert r.status_code == 200, r.text
        return r.json()

    def download(self, uri, **kw):
        r = self.get(uri, **kw)
        assert r.status_code == 200, (uri, r.status_code, r.text[:500])
        return r.content

    def sample_files(self, job):
        """{name: bytes} of every sample file of a SUCCEEDED job, and losses.csv."""
        files = {}
        for s in job["result"]["samples"]:
            files[s["name"] + ".json"] = self.download(s["jsonUri"])
            files[s["name"] + ".glb"] = self.download(s["glbUri"])
        files["losses.csv"] = self.download(job["result"]["lossesUri"])
        return files

    def metrics_text(self, **kw):
        r = self.get("/metrics", **kw)
        assert r.status_code == 200, r.text
        return r.text

    def raw(self, data, timeout=HTTP_TIMEOUT):
        """Sends raw bytes on a new connection; the parsed answer (http.client.HTTPResponse, read)."""
        return raw_request(self.host, self.port, data, timeout)

    def stream(self, job_id, last_event_id=None, timeout=30, headers=None):
        return EventStream(self, f"/v1/jobs/{job_id}:streamEvents", last_event_id, timeout, headers)


def record(method, path, r):
    if r.headers.get("Content-Type", "").startswith("application/json") and r.content:
        try:
            RESPONSES.append((method, path.split("?")[0], r.status_code, r.json()))
        except ValueError:
            pass


class RawResponse:
    def __init__(self, status, headers, body):
        self.status, self.headers, self.body = status, headers, body

    def json(self):
        return json.loads(self.body)


def raw_request(host, port, data, timeout=HTTP_TIMEOUT):
    """One request as raw bytes; returns RawResponse (status, headers dict lower-case, body)."""
    with socket.create_connection((host, port), timeout=timeout) as sock:
        sock.sendall(data)
        r = http.client.HTTPResponse(sock)
        r.begin()
        body = r.read()
        encoding = r.getheader("Content-Encoding", "")
        if encoding == "gzip":
            body = zlib.decompress(body, 16 + zlib.MAX_WBITS)
        elif encoding == "deflate":
            body = zlib.decompress(body)
        elif encoding:
            raise AssertionError(f"unexpected Content-Encoding {encoding}")
        return RawResponse(r.status, {k.lower(): v for k, v in r.getheaders()}, body)


class EventStream:
    """GET .../:streamEvents read as Server-Sent Events (id, event, data, retry; comments kept)."""

    def __init__(self, server, path, last_event_id=None, timeout=30, headers=None):
        self.path = path
        self.conn = http.client.HTTPConnection(server.host, server.port, timeout=timeout)
        h = dict(headers or {})
        if last_event_id is not None:
            h["Last-Event-ID"] = str(last_event_id)
        self.conn.request("GET", path, headers=h)
        self.response = self.conn.getresponse()
        self.status = self.response.status
        self.headers = {k.lower(): v for k, v in self.response.getheaders()}
        self.retry = None
        self.comments = []
        self.lines = []  # every raw line, in order

    def body(self):
        return self.response.read()

    def events(self, deadline_s=60):
        """Yields every event as {"id", "event", "data", "t"} until the stream ends."""
        deadline_s *= TIME_SCALE
        deadline = time.monotonic() + deadline_s
        block = {}
        data = []
        while True:
            if time.monotonic() > deadline:
                pytest.fail(f"{self.path}: the stream did not end within {deadline_s} s")
            raw = self.response.readline()
            if not raw:
                return
            self.lines.append(raw)
            line = raw.decode().rstrip("\n").rstrip("\r")
            if line == "":
                if data or block:
                    event = {"id": block.get("id"), "event": block.get("event", "message"),
                             "data": "\n".join(data), "t": time.monotonic()}
                    if event["id"] is not None:
                        event["id"] = int(event["id"])
                    if event["data"].startswith("{"):
                        event["json"] = json.loads(event["data"])
                        RESPONSES.append(("SSE", self.path, event["event"], event["json"]))
                    yield event
                block, data = {}, []
                continue
            if line.startswith(":"):
                self.comments.append(line[1:].strip())
                continue
            field, _, value = line.partition(":")
            value = value[1:] if value.startswith(" ") else value
            if field == "data":
                data.append(value)
            elif field == "retry":
                self.retry = int(value)
            elif field in ("id", "event"):
                block[field] = value

    def close(self):
        self.conn.close()


# ---- answers ----

STATUS_NAMES = {400: "INVALID_ARGUMENT", 401: "UNAUTHENTICATED", 404: "NOT_FOUND", 405: "UNIMPLEMENTED",
                409: "ALREADY_EXISTS", 411: "INVALID_ARGUMENT", 413: "INVALID_ARGUMENT", 415: "INVALID_ARGUMENT",
                429: "RESOURCE_EXHAUSTED", 503: "UNAVAILABLE"}


def check_envelope(status, content_type, body):
    """The one error envelope (http_reply.h); returns the error object."""
    assert content_type.startswith("application/json"), content_type
    assert isinstance(body, dict) and set(body) == {"error"}, body
    err = body["error"]
    assert set(err) == {"code", "message", "status", "details"}, err
    assert err["code"] == status, err
    precondition = reason_of(err) in ("JOB_ALREADY_TERMINAL", "JOB_NOT_TERMINAL", "JOB_NOT_SUCCEEDED")
    if precondition:
        assert err["status"] == "FAILED_PRECONDITION", err
    elif status in STATUS_NAMES:
        assert err["status"] == STATUS_NAMES[status], err
    assert isinstance(err["message"], str) and err["message"], err
    infos = [d for d in err["details"] if d["@type"] == "type.googleapis.com/google.rpc.ErrorInfo"]
    assert len(infos) == 1, err
    assert infos[0]["domain"] == "hoidini.local", err
    assert infos[0]["reason"] and infos[0]["reason"] == infos[0]["reason"].upper(), err
    return err


def reason_of(err):
    return next(d["reason"] for d in err["details"] if d["@type"].endswith("google.rpc.ErrorInfo"))


def violations_of(err):
    out = []
    for d in err["details"]:
        if d["@type"] == "type.googleapis.com/google.rpc.BadRequest":
            out += d["fieldViolations"]
    return out


def assert_error(r, status, reason, field=None):
    """`r` (requests.Response) is the envelope with this status and reason (and a violation of `field`)."""
    assert r.status_code == status, (r.status_code, r.text[:1000])
    err = check_envelope(status, r.headers.get("Content-Type", ""), r.json())
    assert reason_of(err) == reason, err
    if field is not None:
        fields = [v["field"] for v in violations_of(err)]
        assert field in fields, (field, err)
        for v in violations_of(err):
            assert v["description"], v
    return err


# ---- files ----

def validate_glb(path):
    """Runs the pinned Khronos glTF-Validator (tests/js); returns its report (JSON)."""
    if not (REPO / "tests/js/node_modules/gltf-validator").is_dir():
        pytest.fail("tests/js/node_modules is missing: run scripts/install-deps")
    p = subprocess.run(["node", str(NODE_VALIDATOR), str(path)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, f"glTF validator failed ({p.returncode}): {p.stdout} {p.stderr}"
    return json.loads(p.stdout)


def box(size=0.06, center=(0, 0, 0)):
    """A closed box of edge `size` (metres): 8 vertices, 12 triangles (outward, counter-clockwise)."""
    h = size / 2
    v = [(center[0] + x * h, center[1] + y * h, center[2] + z * h)
         for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    f = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
         (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    return v, f


def obj_bytes(size=0.06, vertices=None):
    v, f = box(size)
    v = vertices or v
    lines = ["# a box"] + [f"v {x!r} {y!r} {z!r}" for x, y, z in v] + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in f]
    return ("\n".join(lines) + "\n").encode()


def ply_bytes(size=0.06):
    v, f = box(size)
    head = ["ply", "format ascii 1.0", f"element vertex {len(v)}", "property float x", "property float y",
            "property float z", f"element face {len(f)}", "property list uchar int vertex_indices", "end_header"]
    lines = head + [f"{x} {y} {z}" for x, y, z in v] + [f"3 {a} {b} {c}" for a, b, c in f]
    return ("\n".join(lines) + "\n").encode()


def stl_bytes(size=0.06):
    """Binary STL."""
    v, f = box(size)
    out = b"hoidini test box".ljust(80, b" ") + struct.pack("<I", len(f))
    for a, b, c in f:
        out += struct.pack("<3f", 0, 0, 0)
        for i in (a, b, c):
            out += struct.pack("<3f", *v[i])
        out += b"\0\0"
    return out


def png_bytes(width=4, height=4):
    """A red and blue checker as an RGB PNG."""
    rows = b"".join(b"\0" + b"".join(b"\xff\0\0" if (x + y) % 2 else b"\0\0\xff" for x in range(width))
                    for y in range(height))
    chunk = lambda kind, data: (struct.pack(">I", len(data)) + kind + data
                                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


def glb_bytes(gltf, binary):
    """A GLB of a glTF JSON object and its binary chunk."""
    text = json.dumps(gltf).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    body = struct.pack("<I4s", len(text), b"JSON") + text + struct.pack("<I4s", len(binary), b"BIN\0") + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


def glb_json(glb):
    """The JSON chunk of a GLB."""
    n = struct.unpack("<I", glb[12:16])[0]
    return json.loads(glb[20:20 + n])


def textured_box_glb(size=0.06, png=None):
    """A textured box as a glTF exporter writes one: 24 vertices (4 per face, each face mapping the
    whole image), positions, TEXCOORD_0, uint16 indices, and the PNG in a bufferView."""
    png = png or png_bytes()
    h = size / 2
    faces = [((0, 0, 1), (1, 0, 0)), ((0, 0, -1), (1, 0, 0)), ((1, 0, 0), (0, 1, 0)), ((-1, 0, 0), (0, 1, 0)),
             ((0, 1, 0), (0, 0, 1)), ((0, -1, 0), (0, 0, 1))]
    pos, uv, idx = [], [], []
    for n, u in faces:
        v = (n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0])
        base = len(pos)
        for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            pos.append(tuple(h * (n[k] + a * u[k] + b * v[k]) for k in range(3)))
            uv.append(((a + 1) / 2, (1 - b) / 2))
        idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    blob = b"".join(struct.pack("<3f", *p) for p in pos)
    uv_at = len(blob)
    blob += b"".join(struct.pack("<2f", *t) for t in uv)
    idx_at = len(blob)
    blob += struct.pack(f"<{len(idx)}H", *idx)
    blob += b"\0" * (-len(blob) % 4)
    png_at = len(blob)
    blob += png
    gltf = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
            "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
            "textures": [{"source": 0}], "images": [{"bufferView": 3, "mimeType": "image/png"}],
            "buffers": [{"byteLength": len(blob) + (-len(blob) % 4)}],
            "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": uv_at},
                            {"buffer": 0, "byteOffset": uv_at, "byteLength": idx_at - uv_at},
                            {"buffer": 0, "byteOffset": idx_at, "byteLength": 2 * len(idx)},
                            {"buffer": 0, "byteOffset": png_at, "byteLength": len(png)}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": len(pos), "type": "VEC3",
                           "min": [-h] * 3, "max": [h] * 3},
                          {"bufferView": 1, "componentType": 5126, "count": len(uv), "type": "VEC2"},
                          {"bufferView": 2, "componentType": 5123, "count": len(idx), "type": "SCALAR"}]}
    return glb_bytes(gltf, blob)


def textured_obj(size=0.06, mtl="box.mtl", texture="checker.png"):
    """A box OBJ whose faces each map a whole image, and the MTL that names `texture`."""
    v, f = box(size)
    lines = [f"mtllib {mtl}", "usemtl checker"] + [f"v {x!r} {y!r} {z!r}" for x, y, z in v]
    lines += ["vt 0 0", "vt 1 0", "vt 1 1", "vt 0 1"]
    lines += [f"f {a + 1}/{1 + k % 2} {b + 1}/{2 + k % 2} {c + 1}/{3 + k % 2 if k % 2 == 0 else 4}"
              for k, (a, b, c) in enumerate(f)]
    return ("\n".join(lines) + "\n").encode(), f"newmtl checker\nKd 1 1 1\nmap_Kd {texture}\n".encode()


def deep(body):
    return copy.deepcopy(body)
