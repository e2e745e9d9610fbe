"""Fixtures of the container and monitoring tests (tests/docker): the hoidini-server suite's helpers
(tests/server/helpers.py: the server process, quick job bodies, the glTF validator), a real
Prometheus, and the paths of docker/.
"""
import pathlib
import socket
import subprocess
import sys
import time

import pytest
import requests

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "server"))

import helpers  # noqa: E402  (tests/server/helpers.py)

DOCKER = helpers.REPO / "docker"
PROMETHEUS = "/usr/bin/prometheus"


@pytest.fixture(autouse=True)
def _stop_processes():
    """Stops every server and helper process a test started, whatever the outcome."""
    yield
    helpers.stop_all()


def free_port():
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class Prometheus:
    """A real Prometheus on a free loopback port that scrapes `targets` (job "hoidini") every second."""

    def __init__(self, tmp_path, targets):
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.log_path = tmp_path / "prometheus.log"
        config = tmp_path / "prometheus.yml"
        config.write_text("global:\n  scrape_interval: 1s\n  evaluation_interval: 1s\n"
                          "scrape_configs:\n  - job_name: hoidini\n    static_configs:\n"
                          f"      - targets: {list(targets)!r}\n")
        self._log = open(self.log_path, "wb")
        self.proc = helpers.register(subprocess.Popen(
            [PROMETHEUS, f"--config.file={config}", f"--storage.tsdb.path={tmp_path / 'tsdb'}",
             f"--web.listen-address=127.0.0.1:{self.port}", "--log.level=warn"],
            stdout=self._log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL))

    def query(self, expr):
        """The result of an instant query (a list of {"metric", "value"}); fails on an error answer."""
        assert self.proc.poll() is None, self.log_path.read_text()[-3000:]
        r = requests.get(self.url + "/api/v1/query", params={"query": expr}, timeout=10)
        body = r.json()
        assert r.status_code == 200 and body["status"] == "success", (expr, r.status_code, body)
        return body["data"]["result"]

    def wait_for(self, expr, timeout=60):
        """Polls until `expr` returns a series; its result."""
        deadline = time.monotonic() + timeout
        while True:
            try:
                result = self.query(expr)
                if result:
                    return result
            except requests.RequestException:
                pass
            assert time.monotonic() < deadline, f"Prometheus never answered {expr!r}: {self.log_path.read_text()[-3000:]}"
            time.sleep(0.25)


@pytest.fixture
def prometheus(tmp_path):
    """prometheus(targets): starts a Prometheus scraping those host:port targets."""
    if not pathlib.Path(PROMETHEUS).exists():
        pytest.fail("prometheus is not installed (Debian package 'prometheus'; scripts/install-deps installs it)")
    return lambda targets: Prometheus(tmp_path, targets)


@pytest.fixture
def server(tmp_path):
    """server(*flags): starts a ready hoidini-server (build/bin, or $HOIDINI_SERVER) on loopback."""
    return lambda *flags: helpers.ServerProcess(tmp_path / "data", flags, log_dir=tmp_path).start()
