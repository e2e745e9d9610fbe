"""The monitoring files of docker/ as their own tools read them: the Prometheus config
(`promtool check config`), the alert rules (`promtool check rules`, and `promtool test rules` on
alerts.test.yml, which must test every alert) and the compose file (`docker-compose config`).
Fast: no server, no container. Run: python3 -m pytest -q tests/docker/test_prometheus_files.py
"""
import shutil
import subprocess

import pytest
import yaml

from conftest import DOCKER, HERE

PROMETHEUS_DIR = DOCKER / "prometheus"
SECRET_IN_CONTAINER = "/run/secrets/hoidini_api_key"


def run(*argv, cwd=None):
    tool = shutil.which(argv[0])
    if tool is None:
        pytest.fail(f"{argv[0]} is not installed (scripts/install-deps installs it)")
    p = subprocess.run([tool, *argv[1:]], capture_output=True, text=True, timeout=120, cwd=cwd)
    assert p.returncode == 0, f"{' '.join(argv)} exited {p.returncode}:\n{p.stdout}\n{p.stderr}"
    return p.stdout


def test_prometheus_config(tmp_path):
    """The config parses, and with its secret present every file it names (rules, key) checks out."""
    run("promtool", "check", "config", "--syntax-only", str(PROMETHEUS_DIR / "prometheus.yml"))
    # The full check opens the key file, which exists only inside the container: a copy of the
    # folder with the key at a local path.
    copy = tmp_path / "prometheus"
    shutil.copytree(PROMETHEUS_DIR, copy)
    key = tmp_path / "hoidini_api_key"
    key.write_text("a-test-key\n")
    config = copy / "prometheus.yml"
    text = config.read_text()
    assert SECRET_IN_CONTAINER in text
    config.write_text(text.replace(SECRET_IN_CONTAINER, str(key)))
    out = run("promtool", "check", "config", str(config))
    assert "SUCCESS: 1 rule files found" in out, out


def test_rules_check():
    out = run("promtool", "check", "rules", str(PROMETHEUS_DIR / "alerts.yml"))
    assert "SUCCESS" in out, out


def test_rules_unit_tests_cover_every_alert():
    """promtool test rules passes, and alerts.test.yml fires every alert of alerts.yml."""
    run("promtool", "test", "rules", "alerts.test.yml", cwd=HERE)
    rules = yaml.safe_load((PROMETHEUS_DIR / "alerts.yml").read_text())
    alerts = {r["alert"] for g in rules["groups"] for r in g["rules"] if "alert" in r}
    tests = yaml.safe_load((HERE / "alerts.test.yml").read_text())
    fired = {t["alertname"] for case in tests["tests"] for t in case.get("alert_rule_test", []) if t["exp_alerts"]}
    assert alerts == fired, f"alerts without a firing test: {sorted(alerts - fired)}"


def test_compose_file():
    """docker-compose validates the compose file, and every local file it mounts exists."""
    compose = DOCKER / "compose.yaml"
    run("docker-compose", "-f", str(compose), "config", "-q")
    spec = yaml.safe_load(compose.read_text())
    for service in spec["services"].values():
        for volume in service.get("volumes", []):
            source = volume.split(":")[0]
            if source.startswith("."):
                assert (DOCKER / source).exists(), f"compose.yaml mounts {source}, which does not exist"
