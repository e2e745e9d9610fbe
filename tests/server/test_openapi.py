"""api/openapi.yaml against the real answers: every JSON body the suite saw (and a scenario of its
own, so this file also runs alone) validates against the schema its path, method and status name.
Runs last (conftest.py orders it)."""
import re

import pytest

import helpers
from helpers import busy_job, quick_job

SPEC = helpers.REPO / "api/openapi.yaml"
SSE_SCHEMAS = {"state": "Job", "completed": "Job", "progress": "JobProgress", "log": "JobLog"}


def load_spec():
    if not SPEC.is_file():
        pytest.skip("api/openapi.yaml missing")
    yaml = pytest.importorskip("yaml")
    with open(SPEC) as f:
        return yaml.safe_load(f)


class Spec:
    def __init__(self, doc):
        import jsonschema
        self.doc = doc
        self.jsonschema = jsonschema
        self.resolver = jsonschema.RefResolver.from_schema(doc)
        self.templates = []
        for template in doc.get("paths", {}):
            parts = re.split(r"(\{[^}]+\})", template)
            regex = "".join("[^/:]+?" if p.startswith("{") else re.escape(p) for p in parts)
            literal = sum(len(p) for p in parts if not p.startswith("{"))
            self.templates.append((literal, template, re.compile(f"^{regex}$")))
        self.templates.sort(reverse=True)

    def deref(self, node):
        while isinstance(node, dict) and "$ref" in node:
            _, node = self.resolver.resolve(node["$ref"])
        return node

    def template_of(self, path):
        return next((t for _, t, rx in self.templates if rx.match(path)), None)

    def response_schema(self, method, path, status):
        """The JSON schema of that answer, or a string saying why there is none."""
        template = self.template_of(path)
        if template is None:
            return {"$ref": "#/components/schemas/Error"} if status >= 400 else f"no path matches {path}"
        op = self.deref(self.doc["paths"][template]).get(method.lower())
        if op is None:
            return {"$ref": "#/components/schemas/Error"} if status >= 400 else f"no {method} on {template}"
        responses = op.get("responses", {})
        for key in (str(status), f"{status // 100}XX", "default"):
            if key in responses:
                content = self.deref(responses[key]).get("content", {})
                media = next((v for k, v in content.items() if k.startswith("application/json")), None)
                if media is None or "schema" not in media:
                    return f"{method} {template} {key} declares no JSON body"
                return media["schema"]
        return f"{method} {template} documents no {status} answer"

    def errors(self, schema, body):
        validator = self.jsonschema.Draft202012Validator(
            schema, resolver=self.resolver, format_checker=self.jsonschema.Draft202012Validator.FORMAT_CHECKER)
        return [f"{'/'.join(map(str, e.absolute_path)) or '(root)'}: {e.message[:300]}"
                for e in validator.iter_errors(body)]


def scenario(server):
    """A tour of the routes, so that every schema sees an answer even when this file runs alone."""
    s = server("--workers", "1", "--queue-capacity", "1")
    s.get("/healthz"), s.get("/readyz"), s.get("/v1/info"), s.get("/v1/objects")
    first = quick_job(requestId="openapi-1", prompt="pick up the zorblax mug")  # a warning: a log event
    job = s.wait(s.create(first)["id"])
    s.get(f"/v1/jobs/{job['id']}")
    s.create(first)
    s.post("/v1/jobs", json=dict(first, frames=41))  # 409
    s.post("/v1/jobs", json=quick_job(frames=0, seed="x"))  # 400 with violations
    s.post("/v1/jobs", data=b"{", headers={"Content-Type": "application/json"})
    s.get("/v1/jobs", params={"pageSize": 1})
    s.get("/v1/jobs", params={"pageSize": -1})
    s.get("/v1/jobs/" + "a" * 26)
    s.get("/v1/nothing")
    st = s.stream(job["id"], last_event_id=0)
    list(st.events())
    st.close()
    mesh = s.post("/v1/meshes", params={"format": "obj"}, data=helpers.obj_bytes()).json()
    s.get(f"/v1/meshes/{mesh['id']}")
    s.post("/v1/meshes", params={"format": "obj"}, data=b"garbage")
    busy = s.create(busy_job())["id"]
    s.wait_state(busy, "RUNNING")
    s.get(f"/v1/jobs/{busy}")
    s.get(f"/v1/jobs/{busy}/samples/0.json")  # JOB_NOT_SUCCEEDED
    queued = s.create(quick_job())["id"]
    s.post("/v1/jobs", json=quick_job())  # 429
    s.get("/v1/jobs")
    s.cancel(queued)
    s.cancel(busy)
    s.wait(busy)
    s.delete(f"/v1/jobs/{queued}")
    s.delete(f"/v1/jobs/{job['id']}")


def test_answers_match_the_openapi_schemas(server):
    """Every JSON answer (and SSE event) of the suite validates against api/openapi.yaml."""
    spec = Spec(load_spec())
    scenario(server)
    assert helpers.RESPONSES, "no answers were collected"
    problems, checked, seen = [], 0, set()
    for method, path, status, body in helpers.RESPONSES:
        if method == "SSE":
            event = status
            if event not in SSE_SCHEMAS:
                continue
            schema = {"$ref": f"#/components/schemas/{SSE_SCHEMAS[event]}"}
            where = f"SSE {event} of {path}"
        else:
            schema = spec.response_schema(method, path, status)
            where = f"{method} {path} {status}"
        if isinstance(schema, str):
            problems.append(f"{where}: {schema}")
            continue
        key = (where, repr(body)[:2000])
        if key in seen:
            continue
        seen.add(key)
        checked += 1
        for e in spec.errors(schema, body):
            problems.append(f"{where}: {e}")
    print(f"\nopenapi: {checked} distinct answers checked, {len(problems)} problems")
    unique = sorted(set(re.sub(r"/v1/(jobs|meshes)/[a-z0-9-]+", r"/v1/\1/{id}", p) for p in problems))
    assert not unique, f"{len(unique)} distinct problems:\n" + "\n".join(unique[:40])
