"""/metrics: the text format as prometheus_client parses it, and a real Prometheus scraping it."""
import os
import socket
import subprocess
import time

import pytest
import requests
from prometheus_client.parser import text_string_to_metric_families

import helpers
from helpers import quick_job

PROMETHEUS = "/usr/bin/prometheus"


def samples(text):
    """{(name, frozenset(labels)): value} of every sample."""
    out = {}
    for family in text_string_to_metric_families(text):
        for sm in family.samples:
            out[(sm.name, frozenset(sm.labels.items()))] = sm.value
    return out


def total(values, name, **labels):
    return sum(v for (n, ls), v in values.items() if n == name and set(labels.items()) <= set(ls))


def test_metrics_parse_and_names(server):
    """/metrics parses; every name is hoidini_* or process_*, none has ':'; the families are there."""
    s = server()
    r = s.get("/metrics")
    assert r.status_code == 200 and r.headers["Content-Type"].startswith("text/plain; version=0.0.4")
    families = list(text_string_to_metric_families(r.text))
    names = {f.name for f in families}
    for f in families:
        assert ":" not in f.name, f.name
        assert f.name.startswith(("hoidini_", "process_")), f.name
        assert f.documentation, f.name
        for sm in f.samples:
            assert ":" not in sm.name, sm.name
    for want in ("hoidini_jobs_created", "hoidini_http_requests", "hoidini_jobs", "hoidini_queue_depth",
                 "hoidini_ready", "hoidini_workers", "hoidini_job_duration_seconds", "hoidini_build_info"):
        assert want in names, (want, sorted(names))
    v = samples(r.text)
    assert v[("hoidini_ready", frozenset())] == 1
    assert v[("hoidini_workers", frozenset())] == 1
    assert v[("hoidini_http_threads", frozenset())] >= 8
    assert v[("hoidini_http_threads_busy", frozenset())] == 1, "the scrape itself"
    # Every state and rejection reason exists from the start.
    for state in ("QUEUED", "RUNNING", "CANCELLING", "SUCCEEDED", "FAILED", "CANCELLED"):
        assert ("hoidini_jobs", frozenset({("state", state)})) in v
    assert ("hoidini_jobs_rejected_total", frozenset({("reason", "QUEUE_FULL")})) in v


def test_metrics_move_after_a_job(server):
    """A job moves hoidini_jobs_created_total, hoidini_jobs_finished_total and hoidini_http_requests_total."""
    s = server()
    before = samples(s.metrics_text())
    job = s.wait(s.create(quick_job())["id"])
    assert job["state"] == "SUCCEEDED"
    s.post("/v1/jobs", json=quick_job(frames=0))  # one rejection
    after = samples(s.metrics_text())
    assert total(after, "hoidini_jobs_created_total") == total(before, "hoidini_jobs_created_total") + 1
    assert total(after, "hoidini_jobs_finished_total", state="SUCCEEDED") == 1
    assert total(after, "hoidini_jobs", state="SUCCEEDED") == 1
    assert total(after, "hoidini_jobs_rejected_total", reason="INVALID_ARGUMENT") == 1
    posts = total(after, "hoidini_http_requests_total", route="/v1/jobs", method="POST")
    assert posts == total(before, "hoidini_http_requests_total", route="/v1/jobs", method="POST") + 2
    assert total(after, "hoidini_http_requests_total", route="/v1/jobs", method="POST", code="200") == 1
    assert total(after, "hoidini_http_requests_total") > total(before, "hoidini_http_requests_total")
    assert total(after, "hoidini_job_duration_seconds_count", state="SUCCEEDED") == 1
    assert total(after, "hoidini_dno_steps_total") > 0


def free_port():
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def test_prometheus_scrapes_the_server(server, tmp_path):
    """A real Prometheus scraping /metrics on loopback every second answers hoidini_ready == 1."""
    if not os.path.exists(PROMETHEUS):
        pytest.skip("prometheus is not installed (Debian package 'prometheus'; scripts/install-deps installs it)")
    s = server()
    port = free_port()
    config = tmp_path / "prometheus.yml"
    config.write_text(f"""global:
  scrape_interval: 1s
  evaluation_interval: 1s
scrape_configs:
  - job_name: hoidini
    metrics_path: /metrics
    static_configs:
      - targets: ["127.0.0.1:{s.port}"]
""")
    log = open(tmp_path / "prometheus.log", "wb")
    prom = helpers.register(subprocess.Popen(
        [PROMETHEUS, f"--config.file={config}", f"--storage.tsdb.path={tmp_path / 'tsdb'}",
         f"--web.listen-address=127.0.0.1:{port}", "--log.level=warn"],
        stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL))
    url = f"http://127.0.0.1:{port}/api/v1/query"
    deadline = time.monotonic() + 60
    last = None
    while True:
        assert prom.poll() is None, (tmp_path / "prometheus.log").read_text()[-3000:]
        try:
            r = requests.get(url, params={"query": "hoidini_ready"}, timeout=5)
            last = r.text
            if r.status_code == 200:
                result = r.json()["data"]["result"]
                if result:
                    break
        except requests.RequestException as e:
            last = repr(e)
        assert time.monotonic() < deadline, f"Prometheus never saw hoidini_ready: {last}"
        time.sleep(0.25)
    [series] = result
    assert series["value"][1] == "1", series
    assert series["metric"]["job"] == "hoidini" and series["metric"]["instance"] == f"127.0.0.1:{s.port}"
    up = requests.get(url, params={"query": "up"}, timeout=5).json()["data"]["result"]
    assert [x["value"][1] for x in up] == ["1"], up
    helpers.terminate(prom)
    log.close()
