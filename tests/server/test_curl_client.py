"""client/curl: submit.sh, watch.sh, download.sh and cancel.sh run with /bin/sh against the server."""
import json
import os
import subprocess

import helpers
from helpers import busy_job, quick_job

CLIENT = helpers.REPO / "client/curl"
KEY = "curl-test-key"


def run(script, *args, server, key=KEY, cwd=None, stdin=None, timeout=120):
    env = dict(os.environ, HOIDINI_URL=server.base)
    env.pop("HOIDINI_API_KEY", None)
    if key:
        env["HOIDINI_API_KEY"] = key
    return subprocess.run(["/bin/sh", str(CLIENT / script), *args], capture_output=True, text=True, env=env,
                          cwd=cwd, input=stdin, timeout=timeout)


def test_submit_watch_download(server, tmp_path):
    """submit.sh prints the id, watch.sh prints progress and exits 0, download.sh fetches both files."""
    s = server("--api-key", KEY)
    p = run("submit.sh", "--prompt", 'pick up the "mug"', "--object", "mug", "--mode", "inference_only",
            "--frames", "40", "--seed", "3", server=s)
    assert p.returncode == 0, p.stderr
    job_id = p.stdout.strip()
    assert len(job_id) == 26 and p.stdout.count("\n") == 1
    job = s.job(job_id, headers={"X-Api-Key": KEY})
    assert job["request"]["prompt"] == 'pick up the "mug"' and job["request"]["frames"] == 40

    w = run("watch.sh", job_id, server=s)
    assert w.returncode == 0, (w.stdout, w.stderr)
    lines = w.stdout.splitlines()
    assert lines[-1] == "SUCCEEDED"
    assert any(line.startswith("RUNNING phase0 ") and line.endswith("%)") for line in lines), lines

    for ext in ("glb", "json"):
        d = run("download.sh", job_id, "0", ext, server=s, cwd=tmp_path)
        assert d.returncode == 0, d.stderr
        path = tmp_path / d.stdout.strip()
        assert path.name == f"{job_id}_sample_0.{ext}"
        assert path.read_bytes() == s.download(f"/v1/jobs/{job_id}/samples/0.{ext}", headers={"X-Api-Key": KEY})
    assert (tmp_path / f"{job_id}_sample_0.glb").read_bytes()[:4] == b"glTF"
    # watch.sh of a finished job still says how it ended.
    again = run("watch.sh", job_id, server=s)
    assert again.returncode == 0 and again.stdout.splitlines()[-1] == "SUCCEEDED"


def test_submit_file_and_stdin(server, tmp_path):
    """submit.sh FILE and submit.sh - post the file's JSON; a refused body exits 1 with the message."""
    s = server()
    body = tmp_path / "job.json"
    body.write_text(json.dumps(quick_job(seed="5")))
    p = run("submit.sh", str(body), server=s, key=None)
    assert p.returncode == 0, p.stderr
    assert s.job(p.stdout.strip())["request"]["seed"] == "5"
    p = run("submit.sh", "-", server=s, key=None, stdin=json.dumps(quick_job(frames=3)))
    assert p.returncode == 1 and "HTTP 400" in p.stderr and "frames" in p.stderr and p.stdout == ""


def test_cancel_and_watch_fail(server, tmp_path):
    """cancel.sh of a running job prints CANCELLING; watch.sh then exits 1 with CANCELLED."""
    s = server("--workers", "1")
    body = tmp_path / "busy.json"
    body.write_text(json.dumps(busy_job()))
    job_id = run("submit.sh", str(body), server=s, key=None).stdout.strip()
    s.wait_state(job_id, "RUNNING")
    c = run("cancel.sh", job_id, server=s, key=None)
    assert c.returncode == 0 and c.stdout.strip() == "CANCELLING", (c.stdout, c.stderr)
    w = run("watch.sh", job_id, server=s, key=None)
    assert w.returncode == 1 and w.stdout.splitlines()[-1] == "CANCELLED", (w.stdout, w.stderr)


def test_watch_prints_the_warnings(server):
    """A job queued behind a busy one, watched from the start: its warnings are printed as it starts."""
    s = server("--workers", "1")
    busy = s.create(busy_job())["id"]
    s.wait_state(busy, "RUNNING")
    job_id = s.create(quick_job(prompt="pick up the zorblax mug"))["id"]
    watch = subprocess.Popen(["/bin/sh", str(CLIENT / "watch.sh"), job_id], stdout=subprocess.PIPE, text=True,
                             env={k: v for k, v in dict(os.environ, HOIDINI_URL=s.base).items() if k != "HOIDINI_API_KEY"})
    assert watch.stdout.readline().strip() == "QUEUED"
    s.cancel(busy)
    out, _ = watch.communicate(timeout=120)
    lines = out.splitlines()
    assert watch.returncode == 0 and lines[-1] == "SUCCEEDED", lines
    assert any(line.startswith("WARNING: ") and "zorblax" in line for line in lines), lines


def test_scripts_report_errors(server, tmp_path):
    """A wrong key, an unknown job and bad arguments exit non-zero with a message."""
    s = server("--api-key", KEY)
    p = run("submit.sh", "--prompt", "x", "--object", "mug", server=s, key="wrong")
    assert p.returncode == 1 and "HTTP 401" in p.stderr
    missing = "a" * 26
    downloads = tmp_path / "downloads"
    downloads.mkdir()
    for script, args in (("watch.sh", [missing]), ("cancel.sh", [missing]), ("download.sh", [missing])):
        p = run(script, *args, server=s, cwd=downloads)
        assert p.returncode == 1 and "HTTP 404" in p.stderr, (script, p.stdout, p.stderr)
    assert run("watch.sh", "../etc", server=s).returncode == 1
    assert run("download.sh", missing, "0", "obj", server=s).returncode == 1
    assert run("submit.sh", server=s).returncode == 2
    assert list(downloads.iterdir()) == []  # no partial download left
