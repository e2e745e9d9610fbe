"""Jobs end to end: create, wait, results, ETags, idempotency, listing, deleting, cancelling, the
queue's capacity, /v1/info and the command line's bytes."""
import os
import subprocess
import time

import helpers
from helpers import assert_error, busy_job, quick_job


def test_job_succeeds_and_serves_its_files(server, tmp_path):
    """create -> :wait -> SUCCEEDED; sample JSON, a valid glTF 2 GLB and losses.csv download."""
    s = server()
    r = s.post("/v1/jobs", json=quick_job())
    assert r.status_code == 200, r.text
    job = r.json()
    assert job["state"] in ("QUEUED", "RUNNING") and job["done"] is False  # a free worker may take it at once
    assert job["createTime"] and job["result"] is None and job["error"] is None
    assert r.headers["Location"] == "/v1/jobs/" + job["id"]
    assert job["name"] == "jobs/" + job["id"] and len(job["id"]) == 26
    assert job["request"]["frames"] == 40 and job["request"]["mode"] == "inference_only"

    done = s.wait(job["id"], timeout=60)
    assert done["state"] == "SUCCEEDED", done
    assert done["done"] is True and done["error"] is None and done["attempts"] == 1
    assert done["startTime"] and done["endTime"] and done["expireTime"]
    [sample] = done["result"]["samples"]
    assert sample["frames"] == 40

    doc = s.get(sample["jsonUri"])
    assert doc.status_code == 200 and doc.headers["Content-Type"].startswith("application/json")
    anim = doc.json()
    assert anim["frames"] == 40 and len(anim["root_translation"]) == 40 and len(anim["joint_positions"]) == 40
    assert anim["fps"] == 20.0

    glb = s.get(sample["glbUri"])
    assert glb.status_code == 200 and glb.headers["Content-Type"] == "model/gltf-binary"
    magic, version, length = glb.content[:4], int.from_bytes(glb.content[4:8], "little"), int.from_bytes(glb.content[8:12], "little")
    assert magic == b"glTF" and version == 2 and length == len(glb.content)
    assert str(len(glb.content)) == sample["glbSizeBytes"]
    assert f'filename="{job["id"]}_sample_0.glb"' in glb.headers["Content-Disposition"]
    path = tmp_path / "sample_0.glb"
    path.write_bytes(glb.content)
    report = helpers.validate_glb(path)
    assert report["errors"] == 0, report

    csv = s.get(done["result"]["lossesUri"])
    assert csv.status_code == 200 and csv.headers["Content-Type"].startswith("text/csv")
    assert csv.text.startswith("phase,segment,step,sample,lr,loss")


def test_etag_if_none_match_gives_304(server):
    """A result's ETag is stable; If-None-Match with it -> 304 and no body; another tag -> 200."""
    s = server()
    job = s.wait(s.create(quick_job())["id"])
    uri = job["result"]["samples"][0]["glbUri"]
    first, again = s.get(uri), s.get(uri)
    etag = first.headers["ETag"]
    assert etag.startswith('"') and etag.endswith('"') and again.headers["ETag"] == etag
    cached = s.get(uri, headers={"If-None-Match": etag})
    assert cached.status_code == 304 and cached.content == b""
    assert cached.headers["ETag"] == etag
    other = s.get(uri, headers={"If-None-Match": '"0000000000000000"'})
    assert other.status_code == 200 and other.content == first.content


def test_request_id_is_idempotent(server):
    """The same requestId and body give the same job; another body with it -> 409 REQUEST_ID_REUSED."""
    s = server()
    first = s.create(quick_job(requestId="req-1"))
    again = s.create(quick_job(requestId="req-1"))
    assert again["id"] == first["id"] and again["requestId"] == "req-1"
    r = s.post("/v1/jobs", json=quick_job(requestId="req-1", frames=41))
    assert_error(r, 409, "REQUEST_ID_REUSED")
    # The Idempotency-Key header works the same way.
    h = s.create(quick_job(), headers={"Idempotency-Key": "key-7"})
    assert s.create(quick_job(), headers={"Idempotency-Key": "key-7"})["id"] == h["id"]
    assert s.create(quick_job())["id"] != s.create(quick_job())["id"]  # no key: a new job each time
    # Without a seed the server draws one, yet the same body with the same requestId is the same job.
    unseeded = quick_job(requestId="req-2")
    del unseeded["seed"]
    a, b = s.create(unseeded), s.create(unseeded)
    assert a["id"] == b["id"] and a["request"]["seed"] == b["request"]["seed"] and a["request"]["seed"].isdigit()


def test_list_pages_and_filters(server):
    """GET /v1/jobs pages newest first with pageSize/nextPageToken; filter=state=SUCCEEDED."""
    s = server("--workers", "1")
    ids = [s.create(quick_job(seed=str(i)))["id"] for i in range(5)]
    for i in ids:
        s.wait(i)
    cancelled = s.create(busy_job())["id"]
    s.wait_state(cancelled, "RUNNING")
    queued = s.create(quick_job())["id"]
    s.cancel(queued)
    s.cancel(cancelled)
    s.wait(cancelled)
    everything = list(reversed(ids)) + [cancelled, queued][::-1]
    seen, token, pages = [], None, 0
    while True:
        params = {"pageSize": 2} | ({"pageToken": token} if token else {})
        r = s.get("/v1/jobs", params=params)
        assert r.status_code == 200, r.text
        page = r.json()
        assert len(page["jobs"]) <= 2
        seen += [j["id"] for j in page["jobs"]]
        pages += 1
        token = page["nextPageToken"]
        if not token:
            break
    assert seen == [queued, cancelled] + list(reversed(ids)), seen
    assert sorted(seen) == sorted(everything) and pages == 4
    ok = s.get("/v1/jobs", params={"filter": "state=SUCCEEDED"}).json()
    assert [j["id"] for j in ok["jobs"]] == list(reversed(ids)) and ok["nextPageToken"] == ""
    assert all(j["state"] == "SUCCEEDED" for j in ok["jobs"])
    gone = s.get("/v1/jobs", params={"filter": "state=CANCELLED"}).json()
    assert {j["id"] for j in gone["jobs"]} == {queued, cancelled}


def test_list_refuses_bad_parameters(server):
    """Bad pageSize, filter and pageToken -> 400 naming the parameter."""
    s = server()
    assert_error(s.get("/v1/jobs", params={"pageSize": "-1"}), 400, "INVALID_ARGUMENT", "pageSize")
    assert_error(s.get("/v1/jobs", params={"pageSize": "ten"}), 400, "INVALID_ARGUMENT", "pageSize")
    assert_error(s.get("/v1/jobs", params={"filter": "state=DONE"}), 400, "INVALID_ARGUMENT", "filter")
    assert_error(s.get("/v1/jobs", params={"filter": "name=x"}), 400, "INVALID_ARGUMENT", "filter")
    assert_error(s.get("/v1/jobs", params={"pageToken": "nosuchjob"}), 400, "INVALID_ARGUMENT", "pageToken")


def test_delete_finished_job_then_404(server):
    """DELETE of a SUCCEEDED job -> 200 {}, then GET, its files and DELETE -> 404 JOB_NOT_FOUND."""
    s = server()
    job = s.wait(s.create(quick_job())["id"])
    r = s.delete(f"/v1/jobs/{job['id']}")
    assert r.status_code == 200 and r.json() == {}
    assert_error(s.get(f"/v1/jobs/{job['id']}"), 404, "JOB_NOT_FOUND")
    assert_error(s.get(job["result"]["samples"][0]["glbUri"]), 404, "JOB_NOT_FOUND")
    assert_error(s.delete(f"/v1/jobs/{job['id']}"), 404, "JOB_NOT_FOUND")
    assert not (s.data_dir / "jobs" / job["id"]).exists()


def test_delete_queued_job_is_refused(server):
    """DELETE of a QUEUED (or RUNNING) job -> 400 JOB_NOT_TERMINAL; the job stays."""
    s = server("--workers", "1")
    running = s.create(busy_job())["id"]
    queued = s.create(quick_job())["id"]
    assert_error(s.delete(f"/v1/jobs/{queued}"), 400, "JOB_NOT_TERMINAL")
    s.wait_state(running, "RUNNING")
    assert_error(s.delete(f"/v1/jobs/{running}"), 400, "JOB_NOT_TERMINAL")
    assert s.job(queued)["state"] == "QUEUED"
    s.cancel(queued)
    s.cancel(running)


def test_cancel_queued_job(server):
    """A QUEUED job behind a busy worker cancels at once: CANCELLED, error.code 1, never started."""
    s = server("--workers", "1")
    busy = s.create(busy_job())["id"]
    s.wait_state(busy, "RUNNING")
    queued = s.create(quick_job())
    assert queued["state"] == "QUEUED" and queued["queuePosition"] == 0
    job = s.cancel(queued["id"])
    assert job["state"] == "CANCELLED" and job["done"] is True
    assert job["error"]["code"] == 1 and job["error"]["status"] == "CANCELLED"
    assert job["startTime"] is None and job["attempts"] == 0
    again = s.cancel(queued["id"])  # cancelling a cancelled job changes nothing
    assert again["state"] == "CANCELLED" and again["endTime"] == job["endTime"]
    assert_error(s.get(f"/v1/jobs/{queued['id']}/samples/0.json"), 400, "JOB_NOT_SUCCEEDED")
    s.cancel(busy)
    assert s.wait(busy, timeout=30)["state"] == "CANCELLED"


def test_cancel_running_job(server):
    """A RUNNING job -> CANCELLING at once, then CANCELLED with error.code 1; prints the latency."""
    s = server("--workers", "1")
    job_id = s.create(busy_job())["id"]
    s.wait_state(job_id, "RUNNING")
    # Let it get into the DNO steps (the slow part) before cancelling.
    deadline = time.monotonic() + 30 * helpers.TIME_SCALE
    while (s.job(job_id).get("progress") or {}).get("phase") in (None, "phase0"):
        assert time.monotonic() < deadline, "no DNO progress in 30 s"
        time.sleep(0.05)
    t0 = time.monotonic()
    job = s.cancel(job_id)
    assert job["state"] == "CANCELLING" and job["done"] is False
    done = s.wait(job_id, timeout=30)
    latency = time.monotonic() - t0
    print(f"\ncancel latency (RUNNING -> CANCELLED): {latency * 1000:.0f} ms")
    assert done["state"] == "CANCELLED" and done["done"] is True
    assert done["error"]["code"] == 1 and done["error"]["status"] == "CANCELLED"
    assert done["result"] is None and done["attempts"] == 1
    assert latency < 10 * helpers.TIME_SCALE, latency
    assert s.cancel(job_id)["state"] == "CANCELLED"


def test_cancel_finished_job_is_refused(server):
    """:cancel of a SUCCEEDED job -> 400 JOB_ALREADY_TERMINAL."""
    s = server()
    job = s.wait(s.create(quick_job())["id"])
    assert_error(s.post(f"/v1/jobs/{job['id']}:cancel"), 400, "JOB_ALREADY_TERMINAL")


def test_queue_full_gives_429(server):
    """--queue-capacity 1 with a busy worker: the second queued job -> 429 QUEUE_FULL, Retry-After, RetryInfo."""
    s = server("--workers", "1", "--queue-capacity", "1")
    busy = s.create(busy_job())["id"]
    s.wait_state(busy, "RUNNING")
    waiting = s.create(quick_job())["id"]
    r = s.post("/v1/jobs", json=quick_job(seed="4"))
    err = assert_error(r, 429, "QUEUE_FULL")
    retry = int(r.headers["Retry-After"])
    assert retry >= 1
    [info] = [d for d in err["details"] if d["@type"] == "type.googleapis.com/google.rpc.RetryInfo"]
    assert info["retryDelay"] == f"{retry}s"
    s.cancel(waiting)  # room again
    assert s.create(quick_job(seed="5"))["state"] == "QUEUED"
    for j in s.get("/v1/jobs").json()["jobs"]:
        if not j["done"]:
            s.cancel(j["id"])


def test_info_has_limits_and_workers(server):
    """GET /v1/info: workers, threadsPerJob, queueCapacity and the limits the flags set."""
    s = server("--workers", "1", "--queue-capacity", "7", "--max-frames", "500", "--max-streams", "3")
    info = s.get("/v1/info").json()
    assert info["workers"] == 1 and info["threadsPerJob"] == 1 and info["queueCapacity"] == 7
    assert info["ready"] is True and info["draining"] is False and info["authRequired"] is False
    assert info["profile"] == "embedded" and info["model"].startswith("embedded.safetensors@")
    limits = info["limits"]
    assert limits["maxFrames"] == 500 and limits["maxStreams"] == 3 and limits["maxSamples"] == 16
    assert "obj" in limits["meshFormats"] and "glb" in limits["meshFormats"]
    assert_error(s.post("/v1/jobs", json=quick_job(frames=501)), 400, "INVALID_ARGUMENT", "frames")


def test_oversubscribed_flags_exit_2():
    """--workers N --threads-per-job 2 on N cores exits 2 with one line about the cores."""
    cores = len(os.sched_getaffinity(0))
    p = subprocess.run([helpers.SERVER, "--port", "0", "--workers", str(min(cores, 64)), "--threads-per-job", "2"],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == 2, (p.returncode, p.stderr)
    assert "cores" in p.stderr and p.stderr.count("\n") == 1, p.stderr
    assert p.stdout == ""


def test_bad_flags_exit_2():
    """Unknown flags and refused combinations exit 2 with one line on stderr."""
    for argv in (["--no-such-flag"], ["--max-streams", "8", "--http-threads", "8"], ["--workers", "0"],
                 ["--log-level", "loud"], ["--mesh-retention", "0"], ["--tombstone-retention", "-1"],
                 ["--worker-nice", "20"], ["--worker-nice", "-1"]):
        p = subprocess.run([helpers.SERVER, "--port", "0", *argv], capture_output=True, text=True, timeout=30)
        assert p.returncode == 2 and p.stderr.startswith("hoidini-server: "), (argv, p.returncode, p.stderr)


def thread_nices(pid):
    """The nice value of each thread of a process (field 19 of /proc/PID/task/TID/stat)."""
    nices = []
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{tid}/stat") as f:
                nices.append(int(f.read().rsplit(")", 1)[1].split()[16]))
        except FileNotFoundError:  # a thread that ended meanwhile
            pass
    return nices


def test_workers_run_at_their_nice(server):
    """--worker-nice N: the worker and the OpenMP threads of its job run at nice N, the rest at 0."""
    threads = 1 if helpers.ONE_THREAD else 2
    s = server("--worker-nice", "7", "--threads-per-job", str(threads), "--allow-oversubscribe")
    job = s.create(busy_job())["id"]
    s.wait_state(job, "RUNNING")
    time.sleep(0.5 * helpers.TIME_SCALE)  # the job's parallel regions have started their OpenMP thread
    nices = thread_nices(s.proc.pid)
    s.cancel(job)
    assert nices.count(7) >= threads and nices.count(0) >= 1 and set(nices) <= {0, 7}, nices


def test_bytes_equal_the_command_line(server, cli, tmp_path):
    """The server's sample_0.json/.glb equal `hoidini generate` with the same request and threads."""
    s = server()
    job = s.wait(s.create(quick_job(prompt="pick up the mug", frames=40, seed="3"))["id"])
    assert job["state"] == "SUCCEEDED"
    out = tmp_path / "cli"
    p = subprocess.run([str(cli), "generate", "--prompt", "pick up the mug", "--object", "mug", "--mode",
                        "inference_only", "--frames", "40", "--seed", "3", "--threads", "1", "--out", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    sample = job["result"]["samples"][0]
    assert s.download(sample["jsonUri"]) == (out / "sample_0.json").read_bytes()
    assert s.download(sample["glbUri"]) == (out / "sample_0.glb").read_bytes()


def test_job_timeout_fails_deadline_exceeded(server):
    """--job-timeout 1: a long job FAILS with error.code 4 DEADLINE_EXCEEDED."""
    s = server("--workers", "1", "--job-timeout", "1")
    job = s.wait(s.create(busy_job())["id"], timeout=60)
    assert job["state"] == "FAILED", job
    assert job["error"]["code"] == 4 and job["error"]["status"] == "DEADLINE_EXCEEDED"
    assert "time limit" in job["error"]["message"]


def test_retention_expires_old_results(server):
    """--retention-jobs 1: the older finished job answers 404 JOB_EXPIRED and leaves the list."""
    s = server("--workers", "1", "--retention-jobs", "1")
    first = s.wait(s.create(quick_job(seed="1"))["id"])
    second = s.wait(s.create(quick_job(seed="2"))["id"])
    deadline = time.monotonic() + 10
    while s.get(f"/v1/jobs/{first['id']}").status_code == 200:  # expiry runs right after the job ends
        assert time.monotonic() < deadline, "the first job never expired"
        time.sleep(0.05)
    assert_error(s.get(f"/v1/jobs/{first['id']}"), 404, "JOB_EXPIRED")
    assert_error(s.get(first["result"]["samples"][0]["glbUri"]), 404, "JOB_EXPIRED")
    assert not (s.data_dir / "jobs" / first["id"] / "result").exists()
    assert [j["id"] for j in s.get("/v1/jobs").json()["jobs"]] == [second["id"]]
    assert s.download(second["result"]["samples"][0]["glbUri"])[:4] == b"glTF"


def test_tombstones_are_forgotten_after_their_time(server):
    """--tombstone-retention 0: an expired job's record goes too (404 JOB_NOT_FOUND, its folder gone)
    and its requestId takes a new job; with the default the tombstone stays (JOB_EXPIRED, above)."""
    s = server("--workers", "1", "--retention", "0", "--tombstone-retention", "0")
    assert s.get("/v1/info").json()["retention"]["tombstoneTtl"] == "0s"
    first = s.wait(s.create(quick_job(requestId="reused"))["id"])
    assert first["state"] == "SUCCEEDED"
    deadline = time.monotonic() + 10
    while (s.data_dir / "jobs" / first["id"]).exists():  # retention runs right after the job ends
        assert time.monotonic() < deadline, "the tombstone was never forgotten"
        time.sleep(0.05)
    assert_error(s.get(f"/v1/jobs/{first['id']}"), 404, "JOB_NOT_FOUND")
    again = s.create(quick_job(requestId="reused", frames=41))
    assert again["id"] != first["id"], "the requestId is free again"


def test_request_id_header_is_echoed(server):
    """A printable X-Request-Id comes back as sent; another (too long, spaces) is replaced by a fresh one."""
    s = server()
    assert s.get("/v1/info", headers={"X-Request-Id": "trace-42"}).headers["X-Request-Id"] == "trace-42"
    for bad in ("x" * 200, "has space"):
        got = s.get("/v1/info", headers={"X-Request-Id": bad}).headers["X-Request-Id"]
        assert got != bad and 0 < len(got) <= 128
    a, b = s.get("/healthz").headers["X-Request-Id"], s.get("/healthz").headers["X-Request-Id"]
    assert a != b


def test_cors_origins(server):
    """--cors-origin O: a preflight from O gets the allow headers; answers to O carry its origin; others get none."""
    origin = "http://localhost:3000"
    s = server("--cors-origin", origin, "--api-key", "k")
    pre = s.request("OPTIONS", "/v1/jobs", headers={"Origin": origin, "Access-Control-Request-Method": "POST"})
    assert pre.status_code == 204
    assert pre.headers["Access-Control-Allow-Origin"] == origin
    assert "POST" in pre.headers["Access-Control-Allow-Methods"]
    assert "Authorization" in pre.headers["Access-Control-Allow-Headers"]
    r = s.get("/v1/info", headers={"Origin": origin, "X-Api-Key": "k"})
    assert r.headers["Access-Control-Allow-Origin"] == origin and "Retry-After" in r.headers["Access-Control-Expose-Headers"]
    denied = s.get("/v1/info", headers={"Origin": origin})  # a 401 still lets the page read why
    assert denied.status_code == 401 and denied.headers["Access-Control-Allow-Origin"] == origin
    other = s.get("/v1/info", headers={"Origin": "http://evil.example", "X-Api-Key": "k"})
    assert "Access-Control-Allow-Origin" not in other.headers
    pre_other = s.request("OPTIONS", "/v1/jobs", headers={"Origin": "http://evil.example"})
    assert "Access-Control-Allow-Origin" not in pre_other.headers
