"""Every query of the Grafana dashboard (docker/grafana/dashboards/hoidini.json) returns data from a
real Prometheus scraping a real hoidini-server that has run a few quick jobs. Grafana itself is not
packaged in Debian, so its variables are substituted here as Grafana would ($job and $instance at
"All", $__rate_interval as one minute). Also checks the dashboard's structure against its
provisioning (docker/grafana/provisioning/).
Run: python3 -m pytest -q tests/docker/test_dashboard_queries.py
"""
import json
import math
import re

import yaml

import helpers
from conftest import DOCKER

GRAFANA = DOCKER / "grafana"
DASHBOARD = GRAFANA / "dashboards" / "hoidini.json"
# Grafana's values for the dashboard's variables: "All" of a multi-value variable is its allValue.
VARIABLES = {"$__rate_interval": "1m", "$job": ".*", "$instance": ".*"}


def substitute(expr):
    for name, value in VARIABLES.items():
        expr = expr.replace(name, value)
    assert "$" not in expr, f"a variable the test does not know: {expr}"
    return expr


def dashboard():
    return json.loads(DASHBOARD.read_text())


def targets():
    """(panel title, expr) of every query of every panel."""
    return [(p["title"], t["expr"]) for p in dashboard()["panels"] for t in p.get("targets", [])]


def test_dashboard_matches_its_provisioning():
    """Panels name the provisioned data source, ids are unique, the provider loads the folder."""
    [source] = yaml.safe_load((GRAFANA / "provisioning/datasources/prometheus.yml").read_text())["datasources"]
    [provider] = yaml.safe_load((GRAFANA / "provisioning/dashboards/hoidini.yml").read_text())["providers"]
    compose = yaml.safe_load((DOCKER / "compose.yaml").read_text())
    assert f"./grafana/dashboards:{provider['options']['path']}:ro" in compose["services"]["grafana"]["volumes"]
    d = dashboard()
    ids = [p["id"] for p in d["panels"]]
    assert len(ids) == len(set(ids)), ids
    for p in d["panels"]:
        if p["type"] == "row":
            continue
        assert p["targets"], p["title"]
        assert p["datasource"] == {"type": "prometheus", "uid": source["uid"]}, p["title"]
        assert all(t["datasource"] == p["datasource"] for t in p["targets"]), p["title"]
    for v in d["templating"]["list"]:
        assert v["datasource"]["uid"] == source["uid"], v["name"]
    for title in ("Queue depth", "Phase duration (mean)", "Phase duration (p95)", "DNO steps per second",
                  "Failures", "HTTP latency (p95)"):
        assert title in {p["title"] for p in d["panels"]}, title


def test_every_query_returns_data(server, prometheus):
    s = server()
    prom = prometheus([f"127.0.0.1:{s.port}"])
    prom.wait_for("hoidini_ready == 1")
    for seed in ("3", "4"):
        job = s.wait(s.create(helpers.quick_job(seed=seed))["id"])
        assert job["state"] == "SUCCEEDED", job
    assert s.post("/v1/jobs", json=helpers.quick_job(frames=0)).status_code == 400  # a refusal
    assert s.get("/v1/jobs/no-such-job").status_code == 404                          # an HTTP error
    # Rates need two samples of each series, the newest taken after the last request.
    prom.wait_for('count_over_time(hoidini_http_requests_total{code="404"}[1m]) >= 2')
    prom.wait_for('hoidini_jobs_finished_total{state="SUCCEEDED"} == 2')

    failures = []
    for title, expr in targets():
        query = substitute(expr)
        result = prom.query(query)
        values = [float(series["value"][1]) for series in result]
        if not any(math.isfinite(v) for v in values):
            failures.append(f"{title}: {query} -> {result}")
    assert not failures, "queries without data:\n" + "\n".join(failures)

    # The variables' queries: label_values(SELECTOR, LABEL) lists LABEL's values of SELECTOR.
    for v in dashboard()["templating"]["list"]:
        selector, label = re.fullmatch(r"label_values\((.+), (\w+)\)", v["query"]["query"]).groups()
        values = {series["metric"].get(label) for series in prom.query(substitute(selector))}
        want = "hoidini" if label == "job" else f"127.0.0.1:{s.port}"
        assert values == {want}, (v["name"], values)
