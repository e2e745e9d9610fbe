"""POST /v1/meshes: raw bodies and forms in OBJ, PLY and STL; content ids; refusals; jobs on a mesh."""
import base64

import helpers
from helpers import assert_error, quick_job


def upload(s, data, **kw):
    r = s.post("/v1/meshes", data=data, **kw)
    assert r.status_code == 200, r.text
    return r.json()


def assert_box(d, fmt, size=0.06):
    assert d["format"] == fmt and d["units"] == "metres" and d["scale"] == 1.0 and d["unitsNote"] is None
    assert d["faces"] == 12 and d["vertices"] >= 8
    assert all(abs(x - size) < 1e-6 for x in d["sizeMetres"]), d
    assert d["name"] == "meshes/" + d["id"]


def test_upload_obj_ply_stl(server):
    """A 6 cm box as OBJ (?format= and Content-Type model/obj), PLY and STL -> its description."""
    s = server()
    obj = upload(s, helpers.obj_bytes(), params={"format": "obj"})
    assert_box(obj, "obj")
    assert obj["sizeBytes"] == str(len(helpers.obj_bytes()))
    by_type = upload(s, helpers.obj_bytes(), headers={"Content-Type": "model/obj"})
    assert by_type["id"] == obj["id"]
    assert_box(upload(s, helpers.ply_bytes(), params={"format": "ply"}), "ply")
    assert_box(upload(s, helpers.stl_bytes(), headers={"Content-Type": "model/stl"}), "stl")
    assert s.get(f"/v1/meshes/{obj['id']}").json() == obj


def test_multipart_upload(server):
    """A form with a 'mesh' file field (format from the file name) -> the same id as the raw upload."""
    s = server()
    raw = upload(s, helpers.obj_bytes(), params={"format": "obj"})
    form = s.post("/v1/meshes", files={"mesh": ("box.OBJ", helpers.obj_bytes(), "application/octet-stream")})
    assert form.status_code == 200, form.text
    assert form.json()["id"] == raw["id"]
    stl = s.post("/v1/meshes", files={"mesh": ("box.stl", helpers.stl_bytes())})
    assert stl.status_code == 200 and stl.json()["format"] == "stl"
    missing = s.post("/v1/meshes", files={"other": ("box.obj", helpers.obj_bytes())})
    assert_error(missing, 400, "INVALID_MESH", "mesh")


def test_same_bytes_same_id(server):
    """The id is the content's: the same bytes twice -> one id; other bytes or units -> another."""
    s = server()
    a = upload(s, helpers.obj_bytes(), params={"format": "obj"})
    b = upload(s, helpers.obj_bytes(), params={"format": "obj"})
    c = upload(s, helpers.obj_bytes(0.08), params={"format": "obj"})
    d = upload(s, helpers.obj_bytes(), params={"format": "obj", "units": "metres"})
    assert a["id"] == b["id"] and len({a["id"], c["id"], d["id"]}) == 3
    assert len(list((s.data_dir / "meshes").glob("*.bin"))) == 3


def test_broken_meshes_are_refused(server):
    """Garbage, empty, NaN coordinates, faceless, a 5 km box -> 400 INVALID_MESH naming the body."""
    s = server()
    nan = helpers.obj_bytes(vertices=[(float("nan"), 0, 0)] + helpers.box()[0][1:])
    cases = {
        "garbage": b"\x00\x01garbage\xff" * 50,
        "nan": nan,
        "no faces": b"v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\n",
        "degenerate": b"v 0 0 0\nv 0 0 0\nv 0 0 0\nf 1 2 3\n",
        "5 km": helpers.obj_bytes(5000),
        "1 mm": helpers.obj_bytes(0.001),
    }
    problems = []
    for name, data in cases.items():
        r = s.post("/v1/meshes", params={"format": "obj"}, data=data)
        try:
            err = assert_error(r, 400, "INVALID_MESH", "body")
            assert "cannot be used" in err["message"]
        except AssertionError as e:
            problems.append(f"{name}: {e}")
    assert not problems, "\n".join(problems)
    assert_error(s.post("/v1/meshes", params={"format": "obj"}, data=b""), 400, "INVALID_MESH", "body")
    assert list((s.data_dir / "meshes").glob("*")) == []


def test_big_boxes_get_a_units_note(server):
    """A 2 m box reads as centimetres and a 200 m box as millimetres, each with a unitsNote."""
    s = server()
    two = upload(s, helpers.obj_bytes(2.0), params={"format": "obj"})
    assert two["units"] == "centimetres" and two["scale"] == 0.01 and "implausible" in two["unitsNote"]
    assert abs(two["sizeMetres"][0] - 0.02) < 1e-6
    huge = upload(s, helpers.obj_bytes(200.0), params={"format": "obj"})
    assert huge["units"] == "millimetres" and huge["scale"] == 0.001 and huge["unitsNote"]
    assert abs(huge["sizeMetres"][0] - 0.2) < 1e-6
    forced = s.post("/v1/meshes", params={"format": "obj", "units": "metres"}, data=helpers.obj_bytes(200.0))
    assert_error(forced, 400, "INVALID_MESH", "body")
    assert_error(s.post("/v1/meshes", params={"format": "obj", "units": "feet"}, data=helpers.obj_bytes()),
                 400, "INVALID_ARGUMENT", "units")


def test_unknown_format_is_415(server):
    """No format, or one the loader lacks -> 415 UNSUPPORTED_MEDIA_TYPE naming format."""
    s = server()
    assert_error(s.post("/v1/meshes", data=helpers.obj_bytes(), headers={"Content-Type": "application/octet-stream"}),
                 415, "UNSUPPORTED_MEDIA_TYPE", "format")
    assert_error(s.post("/v1/meshes", params={"format": "fbx"}, data=helpers.obj_bytes()),
                 415, "UNSUPPORTED_MEDIA_TYPE", "format")


def test_job_on_an_uploaded_mesh(server):
    """{"object": {"meshId": ID}} runs; the request echo describes the mesh; an unknown id -> 400 object.meshId."""
    s = server()
    mesh = upload(s, helpers.obj_bytes(), params={"format": "obj"})
    job = s.wait(s.create(quick_job(prompt="pick up the box", object={"meshId": mesh["id"]}))["id"])
    assert job["state"] == "SUCCEEDED", job
    echo = job["request"]["object"]["mesh"]
    assert echo["name"] == mesh["id"] and echo["format"] == "obj" and echo["units"] == "metres"
    r = s.post("/v1/jobs", json=quick_job(object={"meshId": "ffffffffffffffff-obj"}))
    assert_error(r, 400, "INVALID_ARGUMENT", "object.meshId")
    r = s.post("/v1/jobs", json=quick_job(object={"meshId": "../../etc/passwd"}))
    assert_error(r, 400, "INVALID_ARGUMENT", "object.meshId")


def test_job_on_an_inline_mesh(server):
    """{"object": {"mesh": {"format", "data": base64}}} runs; its GLB is valid glTF."""
    s = server()
    data = base64.b64encode(helpers.stl_bytes()).decode()
    job = s.wait(s.create(quick_job(object={"mesh": {"format": "stl", "data": data}}))["id"])
    assert job["state"] == "SUCCEEDED", job
    assert job["request"]["object"]["mesh"]["format"] == "stl"
    assert s.download(job["result"]["samples"][0]["glbUri"])[:4] == b"glTF"
