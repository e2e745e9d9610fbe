"""The image of docker/Dockerfile, built and run with podman: a job in the container, its GLB through
the glTF-Validator, the HEALTHCHECK, the API key from the environment, the /data volume across two
containers, and a SIGTERM that exits 0.

To stay quick the image is the `runtime-from-host` target: the runtime stage with this build's
`cmake --install` tree, instead of a compilation inside the image. Its base is Debian 12 made by
mmdebstrap from Debian's packages with docker/runtime-packages.txt included, imported into podman
and cached in $XDG_CACHE_HOME/hoidini/docker-base/ (~/.cache/...), keyed by that list.

podman runs with runc (crun refuses hybrid cgroups), a containers.conf without default ulimits
(raising them may be refused), host networking, and --format docker (OCI drops HEALTHCHECK). The
test skips only when podman cannot run a container at all.
Run: python3 -m pytest -q tests/docker/test_container.py   ($HOIDINI_BUILD_DIR: the build, default build/)
"""
import hashlib
import json
import os
import pathlib
import secrets
import shutil
import subprocess
import time

import pytest
import requests

import helpers
from conftest import DOCKER, free_port

SUITE = "bookworm"
BUILD_DIR = pathlib.Path(os.environ.get("HOIDINI_BUILD_DIR") or helpers.REPO / "build")
CACHE = pathlib.Path(os.environ.get("XDG_CACHE_HOME") or pathlib.Path.home() / ".cache") / "hoidini" / "docker-base"
IMAGE = "localhost/hoidini-server:test"
UID = "10001"  # the image's user (docker/Dockerfile)


class Podman:
    """`podman --runtime runc ...` with the test's containers.conf."""

    def __init__(self, tmp_path):
        if shutil.which("podman") is None:
            pytest.skip("podman is not installed (Debian packages podman, runc, uidmap, fuse-overlayfs, slirp4netns)")
        if shutil.which("runc") is None:
            pytest.fail("runc is not installed (Debian package runc; scripts/install-deps installs it)")
        conf = tmp_path / "containers.conf"
        conf.write_text("[containers]\ndefault_ulimits = []\n")
        self.env = {**os.environ, "CONTAINERS_CONF": str(conf)}

    def run(self, *args, check=True, timeout=120):
        p = subprocess.run(["podman", "--runtime", "runc", *args], capture_output=True, text=True,
                           env=self.env, timeout=timeout)
        if check:
            assert p.returncode == 0, f"podman {' '.join(args)} exited {p.returncode}:\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}"
        return p

    def inspect(self, kind, name, template):
        """`podman KIND inspect --format TEMPLATE NAME` (KIND: container or image)."""
        return self.run(kind, "inspect", "--format", template, name).stdout.strip()


def base_image(podman):
    """The Debian 12 base with the runtime packages: the cached tarball, imported once per key."""
    packages = [line.split("#")[0].strip() for line in (DOCKER / "runtime-packages.txt").read_text().splitlines()]
    packages = sorted(p for p in packages if p)
    key = hashlib.sha256(f"{SUITE} minbase {' '.join(packages)}".encode()).hexdigest()[:16]
    tag = f"localhost/hoidini-base:{SUITE}-{key}"
    if podman.run("image", "exists", tag, check=False).returncode == 0:
        return tag
    tarball = CACHE / f"{SUITE}-minbase-{key}.tar"
    if not tarball.exists():
        if shutil.which("mmdebstrap") is None:
            pytest.fail("mmdebstrap is not installed (Debian package mmdebstrap; scripts/install-deps installs it)")
        CACHE.mkdir(parents=True, exist_ok=True)
        partial = tarball.with_suffix(".partial.tar")
        p = subprocess.run(["mmdebstrap", "--variant=minbase", "--include=" + ",".join(packages), SUITE, str(partial)],
                           capture_output=True, text=True, timeout=900)
        assert p.returncode == 0, f"mmdebstrap exited {p.returncode}:\n{p.stderr[-3000:]}"
        partial.rename(tarball)
    podman.run("import", str(tarball), tag, timeout=300)
    return tag


def install_tree(tmp_path):
    """This build's installed tree (bin/, share/hoidini/)."""
    prefix = tmp_path / "install"
    p = subprocess.run(["cmake", "--install", str(BUILD_DIR), "--prefix", str(prefix)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, f"cmake --install {BUILD_DIR} failed:\n{p.stdout}\n{p.stderr}"
    assert (prefix / "bin/hoidini-server").is_file()
    return prefix


class Container:
    """A detached container of the test image on the host's network, the server on a free loopback port."""

    def __init__(self, podman, name, volume, key):
        self.podman, self.name, self.key = podman, name, key
        self.port = free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        podman.run("run", "-d", "--name", name, "--network", "host", "-v", f"{volume}:/data",
                   "-e", "HOIDINI_HOST=127.0.0.1", "-e", f"HOIDINI_PORT={self.port}",
                   "-e", "HOIDINI_THREADS_PER_JOB=1", "-e", f"HOIDINI_API_KEY={key}", IMAGE)

    def logs(self):
        p = self.podman.run("logs", self.name, check=False)
        return (p.stdout + p.stderr)[-4000:]

    def request(self, method, path, key=True, timeout=helpers.HTTP_TIMEOUT, **kw):
        headers = {"Authorization": f"Bearer {self.key}"} if key else {}
        return requests.request(method, self.base + path, headers=headers, timeout=timeout, **kw)

    def wait_ready(self, timeout=60):
        deadline = time.monotonic() + timeout
        while True:
            assert self.podman.inspect("container", self.name, "{{.State.Running}}") == "true", f"the container exited:\n{self.logs()}"
            try:
                if self.request("GET", "/readyz", key=False).status_code == 200:
                    return
            except requests.RequestException:
                pass
            assert time.monotonic() < deadline, f"not ready within {timeout} s:\n{self.logs()}"
            time.sleep(0.2)

    def wait_job(self, job_id, timeout=60):
        deadline = time.monotonic() + timeout
        while True:
            r = self.request("GET", f"/v1/jobs/{job_id}:wait", params={"timeout": "10s"}, timeout=helpers.HTTP_TIMEOUT + 11)
            assert r.status_code == 200, r.text
            if r.json()["done"]:
                return r.json()
            assert time.monotonic() < deadline, f"job {job_id} not done in {timeout} s:\n{self.logs()}"

    def sigterm(self):
        """SIGTERM (what `podman stop` sends first); the exit code."""
        self.podman.run("kill", "--signal", "TERM", self.name)
        return int(self.podman.run("wait", self.name, timeout=60).stdout.strip())


@pytest.fixture
def podman(tmp_path):
    """podman, with the base image and the test image built; removes the containers, volume and image."""
    pm = Podman(tmp_path)
    base = base_image(pm)
    probe = pm.run("run", "--rm", "--network", "host", base, "true", check=False)
    if probe.returncode != 0:
        pytest.skip(f"podman cannot run containers on this machine: {probe.stderr.strip()[-1000:]}")
    tree = install_tree(tmp_path)
    pm.run("build", "--format", "docker", "--network", "host", "--build-arg", f"BASE={base}",
           "--build-context", f"install={tree}", "--target", "runtime-from-host", "-t", IMAGE,
           "-f", str(DOCKER / "Dockerfile"), str(helpers.REPO), timeout=600)
    pm.names = []
    yield pm
    for name in pm.names:
        pm.run("rm", "--force", name, check=False)
    pm.run("volume", "rm", "--force", f"hoidini-test-{os.getpid()}", check=False)
    pm.run("rmi", "--force", IMAGE, check=False)


def test_image_runs_a_job(podman, tmp_path):
    [image] = json.loads(podman.run("image", "inspect", IMAGE).stdout)
    assert image["Config"]["User"] == "hoidini"
    assert "/data" in image["Config"]["Volumes"]
    assert image["Healthcheck"]["Test"] == ["CMD", "hoidini-healthcheck"], image.get("Healthcheck")

    volume = f"hoidini-test-{os.getpid()}"
    podman.run("volume", "create", volume)
    key = secrets.token_hex(16)
    first = f"hoidini-test-{os.getpid()}-1"
    podman.names.append(first)
    c = Container(podman, first, volume, key)
    c.wait_ready()

    # The health check the image declares, run by podman, turns the container healthy.
    hc = podman.run("healthcheck", "run", first, check=False)
    assert hc.returncode == 0, f"healthcheck: {hc.stdout} {hc.stderr}\n{c.logs()}"
    assert podman.inspect("container", first, "{{.State.Health.Status}}") == "healthy"
    assert podman.run("exec", first, "id", "-u").stdout.strip() == UID

    # The key from HOIDINI_API_KEY is required; /healthz stays open.
    assert c.request("GET", "/v1/info", key=False).status_code == 401
    assert c.request("GET", "/healthz", key=False).status_code == 200
    r = c.request("POST", "/v1/jobs", json=helpers.quick_job())
    assert r.status_code == 200, r.text
    job = c.wait_job(r.json()["id"])
    assert job["state"] == "SUCCEEDED", job
    [sample] = job["result"]["samples"]
    glb = c.request("GET", sample["glbUri"])
    assert glb.status_code == 200 and glb.content[:4] == b"glTF"
    (tmp_path / "sample.glb").write_bytes(glb.content)
    report = helpers.validate_glb(tmp_path / "sample.glb")
    assert report["errors"] == 0, report

    assert c.sigterm() == 0, c.logs()

    # A second container on the same volume serves the job the first one ran.
    second = f"hoidini-test-{os.getpid()}-2"
    podman.names.append(second)
    c2 = Container(podman, second, volume, key)
    c2.wait_ready()
    again = c2.request("GET", f"/v1/jobs/{job['id']}")
    assert again.status_code == 200 and again.json()["state"] == "SUCCEEDED", again.text
    assert c2.request("GET", sample["glbUri"]).content == glb.content
    assert c2.sigterm() == 0, c2.logs()
