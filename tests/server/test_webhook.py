"""Completion webhooks (server/webhook.h) and the fixes found by the suite's first runs: a busy port, a data
folder in use, the phase outputs' links, the first event's queue position, an unencoded list filter."""
import hashlib
import hmac
import http.server
import json
import socket
import subprocess
import threading
import time

import helpers
from helpers import assert_error, quick_job


class Receiver:
    """A loopback HTTP server that records every POST (headers and body)."""

    def __init__(self, status=200, port=0):
        self.posts = []
        outer = self

        class Handler(http.server.BaseHTTPRequestHandler):
            def do_POST(self):
                body = self.rfile.read(int(self.headers["Content-Length"]))
                outer.posts.append({"headers": dict(self.headers), "body": body, "path": self.path})
                self.send_response(status)
                self.send_header("Content-Length", "0")
                self.end_headers()

            def log_message(self, *args):
                pass

        self.httpd = http.server.HTTPServer(("127.0.0.1", port), Handler)
        self.port = self.httpd.server_address[1]
        threading.Thread(target=self.httpd.serve_forever, daemon=True).start()

    def wait(self, n, timeout=30):
        deadline = time.monotonic() + timeout
        while len(self.posts) < n and time.monotonic() < deadline:
            time.sleep(0.05)
        return self.posts

    def close(self):
        self.httpd.shutdown()


def test_webhook_posts_the_signed_final_job(server):
    """A job with notify.url gets its final job JSON POSTed, signed t=..,sha256=HMAC(secret, t.body)."""
    rx = Receiver()
    try:
        s = server("--webhook-allow", f"127.0.0.1:{rx.port}", "--webhook-secret", "s3cret")
        job = s.create(quick_job(notify={"url": f"http://127.0.0.1:{rx.port}/hook?x=1"}))
        assert job["notify"] == {"url": f"http://127.0.0.1:{rx.port}/hook?x=1"}
        done = s.wait(job["id"])
        (post,) = rx.wait(1)
        assert post["path"] == "/hook?x=1"
        assert post["headers"]["X-Hoidini-Job"] == job["id"]
        sig = dict(kv.split("=", 1) for kv in post["headers"]["X-Hoidini-Signature"].split(","))
        want = hmac.new(b"s3cret", sig["t"].encode() + b"." + post["body"], hashlib.sha256).hexdigest()
        assert hmac.compare_digest(sig["sha256"], want)
        sent = json.loads(post["body"])
        assert sent["id"] == job["id"] and sent["state"] == "SUCCEEDED" and sent["done"] is True
        assert sent["result"] == done["result"]
    finally:
        rx.close()


def test_a_webhook_cut_short_by_kill_9_is_sent_after_the_restart(server):
    """Nothing listens at the hook when the job ends, the server is killed during the pause between
    tries: the record says notifyPending; the restarted server delivers it, then clears the flag."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    flags = ("--webhook-allow", f"127.0.0.1:{port}", "--webhook-secret", "k")
    s = server(*flags)
    job = s.wait(s.create(quick_job(notify={"url": f"http://127.0.0.1:{port}/hook"}))["id"])
    record = s.data_dir / "jobs" / job["id"] / "job.json"
    assert json.loads(record.read_text())["notifyPending"] is True  # the first try failed; 1 s pause
    s.kill9()
    rx = Receiver(port=port)
    try:
        server(*flags, data_dir=s.data_dir)
        (post,) = rx.wait(1)
        assert post["headers"]["X-Hoidini-Job"] == job["id"]
        assert json.loads(post["body"])["state"] == "SUCCEEDED"
        deadline = time.monotonic() + 10
        while json.loads(record.read_text())["notifyPending"]:
            assert time.monotonic() < deadline, "still pending after the delivery"
            time.sleep(0.05)
    finally:
        rx.close()


def test_webhook_host_must_be_allowed(server):
    """notify.url outside the allow-list, or on a server without webhooks, is a violation of notify.url."""
    s = server("--webhook-allow", "127.0.0.1:9", "--webhook-secret", "k")
    assert_error(s.post("/v1/jobs", json=quick_job(notify={"url": "http://example.com/h"})), 400,
                 "INVALID_ARGUMENT", "notify.url")
    assert_error(s.post("/v1/jobs", json=quick_job(notify={"url": "ftp://127.0.0.1:9/h"})), 400,
                 "INVALID_ARGUMENT", "notify.url")
    assert_error(s.post("/v1/jobs", json=quick_job(notify="http://127.0.0.1:9/h")), 400, "INVALID_ARGUMENT", "notify")
    off = server()
    assert_error(off.post("/v1/jobs", json=quick_job(notify={"url": "http://127.0.0.1:9/h"})), 400,
                 "INVALID_ARGUMENT", "notify.url")


def test_webhook_needs_a_secret():
    """--webhook-allow without a secret is refused at start (exit 2, one line)."""
    p = subprocess.run([helpers.SERVER, "--port", "0", "--webhook-allow", "127.0.0.1"], capture_output=True,
                       text=True, timeout=30, env={"PATH": "/usr/bin:/bin"})
    assert p.returncode == 2 and "--webhook-secret" in p.stderr, (p.returncode, p.stderr)


def test_a_busy_port_is_refused(server):
    """A second server on a port in use exits 1 (no SO_REUSEPORT: the kernel would split connections)."""
    s = server()
    p = subprocess.run([helpers.SERVER, "--port", str(s.port), "--data-dir", str(s.data_dir) + "-2"],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == 1 and "cannot listen" in p.stderr, (p.returncode, p.stderr)
    assert s.get("/healthz").status_code == 200


def test_phase_outputs_are_served(server):
    """keepPhases: every sample link of the result answers (sample_0_phase0/1 too), and run.json."""
    s = server()
    job = s.wait(s.create(helpers.dno_job(keepPhases=True))["id"])
    uris = [x[k] for x in job["result"]["samples"] for k in ("jsonUri", "glbUri")]
    assert any("_phase0" in u for u in uris) and any("_phase1" in u for u in uris), uris
    for u in uris:
        assert s.get(u).status_code == 200, u
    run = s.get(f"/v1/jobs/{job['id']}/run.json").json()
    assert [m["output"] for m in run["metrics"]] == [x["name"] for x in job["result"]["samples"]]


def test_first_event_has_the_queue_position(server):
    """The first state event of a queued job carries its real queue position (never -1)."""
    s = server("--workers", "1")
    busy = s.create(helpers.busy_job())
    s.wait_state(busy["id"], ["RUNNING"])
    queued = s.create(quick_job())
    assert queued["queuePosition"] == 0
    stream = s.stream(queued["id"], last_event_id=0, timeout=10)  # a replay from the first event
    first = next(iter(stream.events(deadline_s=10)))
    stream.close()
    assert json.loads(first["data"])["queuePosition"] == 0, first
    s.cancel(queued["id"])
    s.cancel(busy["id"])


def test_list_filter_unencoded(server):
    """GET /v1/jobs?filter=state=SUCCEEDED (as typed, not URL-encoded) filters."""
    s = server()
    done = s.wait(s.create(quick_job())["id"])
    with socket.create_connection((s.host, s.port), timeout=10) as sock:
        sock.sendall(b"GET /v1/jobs?filter=state=SUCCEEDED HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
        raw = b""
        while chunk := sock.recv(65536):
            raw += chunk
    head, body = raw.split(b"\r\n\r\n", 1)
    assert head.startswith(b"HTTP/1.1 200"), head
    assert [j["id"] for j in json.loads(body)["jobs"]] == [done["id"]]


def test_a_data_folder_in_use_is_refused(server):
    """A second server on a data folder another one holds exits 1 naming the folder (its LOCK)."""
    s = server()
    p = subprocess.run([helpers.SERVER, "--port", "0", "--data-dir", str(s.data_dir)], capture_output=True,
                       text=True, timeout=30)
    assert p.returncode == 1 and "another hoidini-server uses this data folder" in p.stderr, (p.returncode, p.stderr)
    assert s.get("/healthz").status_code == 200


def test_cancelling_a_queued_job_moves_the_next_one_up(server):
    """Two jobs queued behind a busy one: cancelling the first gives the second queuePosition 0."""
    s = server()
    busy = s.create(helpers.busy_job())
    s.wait_state(busy["id"], ["RUNNING"])
    first, second = s.create(quick_job(seed="11")), s.create(quick_job(seed="12"))
    assert (first["queuePosition"], second["queuePosition"]) == (0, 1)
    s.cancel(first["id"])
    assert s.job(second["id"])["queuePosition"] == 0
    s.cancel(second["id"])
    s.cancel(busy["id"])


def test_a_queued_job_says_when_it_should_start(server):
    """startEstimateSeconds: behind a running job its end by the job's own progress, behind another
    queued one a mean job later; null once it runs or ends."""
    s = server("--workers", "1")
    busy = s.create(helpers.busy_job())
    deadline = time.monotonic() + 60 * helpers.TIME_SCALE
    while (s.job(busy["id"])["progress"] or {}).get("etaSeconds") is None:  # stepping, with an estimate
        assert time.monotonic() < deadline, "the busy job never reported an estimate"
        time.sleep(0.2)
    first = s.create(quick_job(seed="21"))
    eta = s.job(busy["id"])["progress"]["etaSeconds"]
    second = s.create(quick_job(seed="22"))
    a, b = first["startEstimateSeconds"], second["startEstimateSeconds"]
    print(f"\nstart estimates behind a running job (ETA {eta:.1f} s): {a:.1f} s and {b:.1f} s")
    assert 0 < a and abs(a - eta) <= max(5.0, 0.5 * eta), (a, eta)
    assert b > a, (a, b)  # a whole job later (the mean job, 90 s before any has finished)
    assert s.job(busy["id"])["startEstimateSeconds"] is None  # running
    s.cancel(first["id"])
    assert s.job(second["id"])["startEstimateSeconds"] < b  # it moved up
    s.cancel(second["id"])
    s.cancel(busy["id"])
    assert s.job(second["id"])["startEstimateSeconds"] is None  # cancelled
