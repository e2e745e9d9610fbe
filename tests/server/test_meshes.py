"""POST /v1/meshes: raw bodies and forms in OBJ, PLY, STL and GLB; content ids; refusals; jobs on a
mesh; a textured GLB's texture kept in the result."""
import base64
import struct
import time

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


def test_unused_meshes_expire(server):
    """--mesh-retention 1: a mesh no job used for a second goes at the next upload (404, files gone,
    a job naming it 400 object.meshId); uploading it again brings it back under the same id."""
    s = server("--mesh-retention", "1")
    assert s.get("/v1/info").json()["retention"]["meshTtl"] == "1s"
    old = upload(s, helpers.obj_bytes(), params={"format": "obj"})
    assert s.wait(s.create(quick_job(object={"meshId": old["id"]}))["id"])["state"] == "SUCCEEDED"
    time.sleep(1.2)
    new = upload(s, helpers.obj_bytes(size=0.07), params={"format": "obj"})
    assert_error(s.get(f"/v1/meshes/{old['id']}"), 404, "MESH_NOT_FOUND")
    assert not list((s.data_dir / "meshes").glob(old["id"] + "*"))
    assert s.get(f"/v1/meshes/{new['id']}").status_code == 200
    assert_error(s.post("/v1/jobs", json=quick_job(object={"meshId": old["id"]})), 400, "INVALID_ARGUMENT",
                 "object.meshId")
    assert upload(s, helpers.obj_bytes(), params={"format": "obj"})["id"] == old["id"]


def test_a_queued_jobs_mesh_is_kept(server):
    """A mesh named by a job still waiting in the queue outlives its retention, and the job runs on it."""
    s = server("--mesh-retention", "1", "--workers", "1")
    busy = s.create(helpers.busy_job())
    mesh = upload(s, helpers.obj_bytes(), params={"format": "obj"})
    waiting = s.create(quick_job(object={"meshId": mesh["id"]}))
    time.sleep(1.2)
    upload(s, helpers.obj_bytes(size=0.07), params={"format": "obj"})  # runs the expiry
    assert s.get(f"/v1/meshes/{mesh['id']}").status_code == 200
    s.cancel(busy["id"])
    assert s.wait(waiting["id"])["state"] == "SUCCEEDED"


def test_job_on_an_inline_mesh(server):
    """{"object": {"mesh": {"format", "data": base64}}} runs; its GLB is valid glTF."""
    s = server()
    data = base64.b64encode(helpers.stl_bytes()).decode()
    job = s.wait(s.create(quick_job(object={"mesh": {"format": "stl", "data": data}}))["id"])
    assert job["state"] == "SUCCEEDED", job
    assert job["request"]["object"]["mesh"]["format"] == "stl"
    assert s.download(job["result"]["samples"][0]["glbUri"])[:4] == b"glTF"


def test_a_textured_glb_keeps_its_texture_in_the_result(server, tmp_path):
    """A GLB with an embedded PNG: the upload counts its texture, and the job's GLB carries the same PNG
    bytes on a textured object (TEXCOORD_0), valid for the glTF-Validator; a plain mesh has none."""
    s = server()
    png = helpers.png_bytes()
    mesh = upload(s, helpers.textured_box_glb(png=png), headers={"Content-Type": "model/gltf-binary"})
    assert mesh["format"] == "glb" and mesh["textures"] == 1 and mesh["textureNotes"] == [], mesh
    job = s.wait(s.create(quick_job(prompt="pick up the box", object={"meshId": mesh["id"]}))["id"])
    assert job["state"] == "SUCCEEDED", job
    glb = s.download(job["result"]["samples"][0]["glbUri"])
    gltf = helpers.glb_json(glb)
    assert len(gltf["images"]) == 1, gltf.get("images")
    view = gltf["bufferViews"][gltf["images"][0]["bufferView"]]
    start = 20 + struct.unpack("<I", glb[12:16])[0] + 8 + view.get("byteOffset", 0)
    assert glb[start:start + view["byteLength"]] == png
    obj = next(m for m in gltf["meshes"] if m["name"] == "object")
    assert all("TEXCOORD_0" in p["attributes"] for p in obj["primitives"])
    path = tmp_path / "textured.glb"
    path.write_bytes(glb)
    report = helpers.validate_glb(path)
    assert report["errors"] == 0 and report["warnings"] == 0, report
    plain = upload(s, helpers.obj_bytes(), params={"format": "obj"})
    assert plain["textures"] == 0


def test_an_obj_with_its_mtl_and_image_keeps_its_texture(server):
    """A form with the OBJ as `mesh` and its MTL and PNG as `files`: the upload counts the texture and
    the job's GLB carries that PNG; without the PNG the mesh is plain with a note; a file name that
    is not a plain name is refused naming `files`; the same files give the same id."""
    s = server()
    obj, mtl = helpers.textured_obj()
    png = helpers.png_bytes()
    files = [("mesh", ("box.obj", obj)), ("files", ("box.mtl", mtl)), ("files", ("checker.png", png))]
    mesh = upload(s, None, files=files)
    assert mesh["format"] == "obj" and mesh["textures"] == 1 and mesh["textureNotes"] == [], mesh
    assert upload(s, None, files=files)["id"] == mesh["id"]
    job = s.wait(s.create(quick_job(prompt="pick up the box", object={"meshId": mesh["id"]}))["id"])
    assert job["state"] == "SUCCEEDED", job
    glb = s.download(job["result"]["samples"][0]["glbUri"])
    gltf = helpers.glb_json(glb)
    view = gltf["bufferViews"][gltf["images"][0]["bufferView"]]
    start = 20 + struct.unpack("<I", glb[12:16])[0] + 8 + view.get("byteOffset", 0)
    assert glb[start:start + view["byteLength"]] == png
    # Without the image: plain, and the description says why.
    plain = upload(s, None, files=files[:2])
    assert plain["textures"] == 0 and plain["id"] != mesh["id"]
    assert "checker.png" in plain["textureNotes"][0] and "not among the files" in plain["textureNotes"][0], plain
    # After a restart the stored files still give the texture.
    s.stop()
    again = server(data_dir=s.data_dir)
    job = again.wait(again.create(quick_job(seed="9", object={"meshId": mesh["id"]}))["id"])
    assert job["state"] == "SUCCEEDED" and len(helpers.glb_json(again.download(job["result"]["samples"][0]["glbUri"]))["images"]) == 1
    r = again.post("/v1/meshes", files=[("mesh", ("box.obj", obj)), ("files", (".hidden", mtl))])
    assert_error(r, 400, "INVALID_MESH", "files")
