"""API keys: --api-key, --api-key-file and $HOIDINI_API_KEY; /healthz and /readyz stay public."""
import os

from helpers import assert_error, quick_job

KEY = "s3cret-key-0123"


def assert_unauthenticated(r):
    err = assert_error(r, 401, "API_KEY_INVALID")
    assert err["status"] == "UNAUTHENTICATED"
    assert r.headers["WWW-Authenticate"] == "Bearer"


def test_api_key_required(server):
    """With --api-key K: no key or a wrong one -> 401 API_KEY_INVALID + WWW-Authenticate; Bearer K and X-Api-Key K -> 200."""
    s = server("--api-key", KEY)
    for headers in ({}, {"Authorization": "Bearer wrong"}, {"X-Api-Key": KEY[:-1]}, {"X-Api-Key": KEY + "x"},
                    {"Authorization": KEY}, {"Authorization": "Basic " + KEY}, {"Authorization": "Bearer "}):
        assert_unauthenticated(s.get("/v1/info", headers=headers))
    assert_unauthenticated(s.post("/v1/jobs", json=quick_job()))
    assert_unauthenticated(s.get("/v1/jobs"))
    assert_unauthenticated(s.get("/metrics"))
    assert_unauthenticated(s.get("/v1/jobs/" + "a" * 26))
    info = s.get("/v1/info", headers={"Authorization": f"Bearer {KEY}"})
    assert info.status_code == 200 and info.json()["authRequired"] is True
    assert s.get("/v1/info", headers={"X-Api-Key": KEY}).status_code == 200
    job = s.create(quick_job(), headers={"X-Api-Key": KEY})
    done = s.wait(job["id"], headers={"Authorization": f"Bearer {KEY}"})
    assert done["state"] == "SUCCEEDED"
    assert s.get(done["result"]["samples"][0]["glbUri"], headers={"X-Api-Key": KEY}).status_code == 200
    assert_unauthenticated(s.get(done["result"]["samples"][0]["glbUri"]))
    assert s.get("/metrics", headers={"X-Api-Key": KEY}).status_code == 200


def test_health_is_public(server):
    """/healthz and /readyz answer 200 without a key."""
    s = server("--api-key", KEY)
    assert s.get("/healthz").json() == {"status": "SERVING"}
    assert s.get("/readyz").json() == {"status": "SERVING"}


def test_metrics_public_flag(server):
    """--metrics-public serves /metrics without a key; the API still needs one."""
    s = server("--api-key", KEY, "--metrics-public")
    assert s.get("/metrics").status_code == 200
    assert_unauthenticated(s.get("/v1/info"))


def test_key_file_and_environment(server, tmp_path):
    """Keys from --api-key-file (comments and blank lines skipped) and $HOIDINI_API_KEY all work."""
    keys = tmp_path / "keys"
    keys.write_text("# the team's keys\n\nfile-key-1\nfile-key-2\r\n")
    env = dict(os.environ, HOIDINI_API_KEY="env-key")
    s = server("--api-key-file", str(keys), env=env)
    for k in ("file-key-1", "file-key-2", "env-key"):
        assert s.get("/v1/info", headers={"X-Api-Key": k}).status_code == 200, k
    assert_unauthenticated(s.get("/v1/info", headers={"X-Api-Key": "# the team's keys"}))
