"""Shutdown and restarts: SIGTERM drains, kill -9 loses nothing that was accepted."""
import json
import signal
import subprocess
import time

import pytest

import helpers
from helpers import assert_error, busy_job, dno_job, quick_job


def test_sigterm_drains_then_exits_0(server):
    """SIGTERM with a running job: /readyz 503 DRAINING, submissions 503, the job finishes, exit 0."""
    s = server("--workers", "1", "--shutdown-grace", str(60 * helpers.TIME_SCALE))
    job_id = s.create(dno_job(steps=(6, 6)))["id"]
    queued = s.create(quick_job())["id"]
    s.wait_state(job_id, "RUNNING")
    stream = s.stream(queued)
    assert stream.status == 200
    s.signal(signal.SIGTERM)
    deadline = time.monotonic() + 10 * helpers.TIME_SCALE
    while True:
        r = s.get("/readyz")
        if r.status_code == 503:
            break
        assert time.monotonic() < deadline, "readyz never turned 503"
        time.sleep(0.02)
    assert r.json() == {"status": "NOT_SERVING", "reason": "DRAINING"} and r.headers["Retry-After"] == "5"
    assert s.get("/healthz").status_code == 200
    assert_error(s.post("/v1/jobs", json=quick_job()), 503, "SHUTTING_DOWN")
    assert s.get("/v1/info").json()["draining"] is True
    assert s.job(job_id)["state"] == "RUNNING"  # it is given its grace
    # Open streams get an error event and end.
    events = list(stream.events(deadline_s=10))
    stream.close()
    assert events[-1]["event"] == "error" and events[-1]["json"]["code"] == 14, events
    assert s.wait_exit(60) == 0
    # The job finished within the grace: after a restart it is SUCCEEDED, run once; the queued job
    # was not started and runs now.
    again = server("--workers", "1", data_dir=s.data_dir)
    job = again.job(job_id)
    assert job["state"] == "SUCCEEDED" and job["attempts"] == 1, job
    later = again.wait(queued)
    assert later["state"] == "SUCCEEDED" and later["attempts"] == 1


def test_sigterm_past_the_grace_reruns_the_job(server):
    """SIGTERM with --shutdown-grace 0 stops a running job; the next start runs it again (attempts 2)."""
    s = server("--workers", "1", "--shutdown-grace", "0")
    job_id = s.create(dno_job(steps=(6, 6)))["id"]
    s.wait_state(job_id, "RUNNING")
    s.signal(signal.SIGTERM)
    assert s.wait_exit(30) == 0
    record = json.loads((s.data_dir / "jobs" / job_id / "job.json").read_text())
    assert record["state"] == "RUNNING"
    again = server("--workers", "1", data_dir=s.data_dir)
    job = again.wait(job_id, timeout=120)
    assert job["state"] == "SUCCEEDED" and job["attempts"] == 2, job


def test_second_signal_exits_at_once(server):
    """A second SIGTERM during the drain exits 130 without waiting for the job."""
    s = server("--workers", "1", "--shutdown-grace", "60")
    job_id = s.create(busy_job())["id"]
    s.wait_state(job_id, "RUNNING")
    s.signal(signal.SIGTERM)
    deadline = time.monotonic() + 10
    while s.get("/readyz").status_code != 503:
        assert time.monotonic() < deadline
        time.sleep(0.02)
    t0 = time.monotonic()
    s.signal(signal.SIGTERM)
    assert s.wait_exit(10) == 130
    assert time.monotonic() - t0 < 5


def test_kill_9_and_restart(server):
    """kill -9 then the same --data-dir: finished jobs served byte-identical, the queued job runs, the
    running one is rerun (attempts 2) and its files equal an uninterrupted run's."""
    s = server("--workers", "1")
    finished = s.wait(s.create(quick_job(requestId="done-1"))["id"])
    assert finished["state"] == "SUCCEEDED"
    finished_files = s.sample_files(finished)
    interrupted_body = dno_job(steps=(6, 6), seed="7")
    interrupted = s.create(interrupted_body)["id"]
    queued = s.create(quick_job(seed="9"))["id"]
    s.wait_state(interrupted, "RUNNING")
    assert s.job(queued)["state"] == "QUEUED"
    s.kill9()

    again = server("--workers", "1", data_dir=s.data_dir)
    same = again.job(finished["id"])
    assert same["state"] == "SUCCEEDED" and same["result"] == finished["result"]
    assert again.sample_files(same) == finished_files
    # The requestId still maps to it.
    assert again.create(quick_job(requestId="done-1"))["id"] == finished["id"]
    rerun = again.wait(interrupted, timeout=120)
    assert rerun["state"] == "SUCCEEDED" and rerun["attempts"] == 2, rerun
    after = again.wait(queued, timeout=60)
    assert after["state"] == "SUCCEEDED" and after["attempts"] == 1
    # The same request run without interruption gives the same files.
    fresh = again.wait(again.create(interrupted_body)["id"], timeout=120)
    assert fresh["attempts"] == 1
    rerun_files, fresh_files = again.sample_files(rerun), again.sample_files(fresh)
    assert sorted(rerun_files) == ["losses.csv", "sample_0.glb", "sample_0.json"]
    for name in rerun_files:
        assert rerun_files[name] == fresh_files[name], name
    # Listed in acceptance order, newest first, across the restart.
    listed = [j["id"] for j in again.get("/v1/jobs").json()["jobs"]]
    assert listed == [fresh["id"], queued, interrupted, finished["id"]]


def test_restart_keeps_meshes(server):
    """An uploaded mesh is found by its id after a restart."""
    s = server()
    mesh = s.post("/v1/meshes", params={"format": "obj"}, data=helpers.obj_bytes()).json()
    s.kill9()
    again = server(data_dir=s.data_dir)
    assert again.get(f"/v1/meshes/{mesh['id']}").json() == mesh
    job = again.wait(again.create(quick_job(object={"meshId": mesh["id"]}))["id"])
    assert job["state"] == "SUCCEEDED", job


def test_newer_data_format_is_refused(tmp_path):
    """A data folder of a newer format version -> exit 1 with one line naming the version."""
    data = tmp_path / "newer"
    data.mkdir()
    (data / "FORMAT").write_text('{"format": "hoidini-server-data", "version": 99}\n')
    p = subprocess.run([helpers.SERVER, "--port", "0", "--data-dir", str(data), "--threads-per-job", "1"],
                       capture_output=True, text=True, timeout=30)
    assert p.returncode == 1 and "version 99" in p.stderr, (p.returncode, p.stderr)


def test_replay_after_restart_ends(server):
    """After a restart, :streamEvents with Last-Event-ID: 0 of a SUCCEEDED job ends with a completed event."""
    s = server()
    job_id = s.wait(s.create(quick_job())["id"])["id"]
    s.kill9()
    again = server("--heartbeat", "0.5", data_dir=s.data_dir)
    st = again.stream(job_id, last_event_id=0, timeout=3)
    events = []
    try:
        for e in st.events(deadline_s=5):
            events.append(e)
    except (OSError, pytest.fail.Exception):  # the deadline or a timeout: the stream did not end
        pass
    finally:
        st.close()
    assert events and events[-1]["event"] == "completed", [(e["id"], e["event"]) for e in events]
