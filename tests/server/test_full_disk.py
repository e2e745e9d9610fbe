"""A full disk: the data folder on a small tmpfs that only the server sees (its own mount namespace,
`unshare -rm`, so no privilege is needed). A job whose result does not fit fails RESOURCE_EXHAUSTED
saying so and leaves no partial file; finished jobs stay served byte for byte; a submission that
cannot even be recorded gets 503; once there is room again, jobs succeed.
"""
import os
import pathlib
import shutil
import subprocess

import pytest

from helpers import assert_error, quick_job

TMPFS_MIB = 8  # a quick job's result is about 0.8 MiB


def _namespaces_work():
    if shutil.which("unshare") is None:
        return False
    probe = subprocess.run(["unshare", "-rm", "sh", "-c", "mount -t tmpfs -o size=1m tmpfs /mnt"],
                           capture_output=True)
    return probe.returncode == 0


pytestmark = pytest.mark.skipif(not _namespaces_work(), reason="cannot mount a tmpfs in a user namespace here")


def _fill(path, leave_bytes):
    """Writes a filler file until the file system has about `leave_bytes` free (0: until it is full)."""
    free = os.statvfs(path.parent).f_bavail * os.statvfs(path.parent).f_frsize
    with open(path, "ab", buffering=0) as f:
        try:
            f.write(b"\0" * max(0, free - leave_bytes))
            if leave_bytes == 0:
                while True:
                    f.write(b"\0" * 4096)
                    f.flush()
        except OSError:
            pass


def test_a_full_disk_fails_the_job_clearly_and_keeps_finished_ones(server, tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    mount = ["unshare", "-rm", "sh", "-c", f'mount -t tmpfs -o size={TMPFS_MIB}m tmpfs "$0" && exec "$@"', str(data)]
    s = server("--workers", "1", data_dir=data, prefix=mount)
    inside = pathlib.Path(f"/proc/{s.proc.pid}/root") / data.relative_to("/")  # the server's view of it
    first = s.wait(s.create(quick_job())["id"])
    assert first["state"] == "SUCCEEDED", first
    before = s.sample_files(first)

    filler = inside / "filler"
    _fill(filler, 64 << 10)  # room for job records, not for a result
    failed = s.wait(s.create(quick_job(seed="4"))["id"])
    assert failed["state"] == "FAILED", failed
    assert failed["error"]["code"] == 8 and "disk is full" in failed["error"]["message"], failed["error"]
    job_dir = inside / "jobs" / failed["id"]
    assert not (job_dir / "result").exists(), list(job_dir.iterdir())
    assert not list(inside.rglob("*.partial"))
    assert s.sample_files(s.job(first["id"])) == before
    assert s.get("/healthz").status_code == 200

    _fill(filler, 0)  # not even a record fits
    r = s.post("/v1/jobs", json=quick_job(seed="5"))
    assert_error(r, 503, "STORAGE_UNAVAILABLE")
    assert r.headers["Retry-After"]

    filler.unlink()
    again = s.wait(s.create(quick_job(seed="6"))["id"])
    assert again["state"] == "SUCCEEDED", again
    assert s.sample_files(s.job(first["id"])) == before
