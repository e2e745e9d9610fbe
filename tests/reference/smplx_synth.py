"""Random models in the real SMPL-X file layout (no SMPL-X data: everything is made up), SMPL-X's
LBS as the smplx package computes it, and the fixtures of the loader's unit tests. numpy only.

The mesh is one closed tube along x, a hand of exactly 778 vertices (the MANO count) at each end:
37 rings of 21 vertices plus the fingertip, so each hand is a disk whose one opening is the wrist
ring, like SMPL-X's. The vertices between the hands carry the forearm, arm and torso parts.

Usage (fixtures of tests/unit/test_smplx_loader.cpp):
  smplx_synth.py model DIR [--seed S]   a valid model: DIR/{model.npz, hand_ids.json, segmentation.json,
                                        anchors.json, hand_ids.pkl}
  smplx_synth.py npy DIR                .npy/.npz files of every supported and refused kind
  smplx_synth.py broken DIR             small .npz models with one defect each (see BROKEN)
"""
import io
import json
import os
import pickle
import struct
import sys
import zipfile

import numpy as np

# SMPL-X's kinematic tree (kintree_table row 0); the root's parent is stored as uint32 -1.
PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 15, 15, 15,
           20, 25, 26, 20, 28, 29, 20, 31, 32, 20, 34, 35, 20, 37, 38, 21, 40, 41, 21, 43, 44, 21, 46, 47,
           21, 49, 50, 21, 52, 53]
JOINTS = 55
RING, HAND_RINGS, MID_RINGS = 21, 37, 12
MANO = 778
PART_NAMES = ["rightHand", "rightUpLeg", "leftArm", "head", "leftEye", "rightEye", "leftLeg", "leftToeBase",
              "leftFoot", "spine1", "spine2", "leftShoulder", "rightShoulder", "rightFoot", "rightArm",
              "leftHandIndex1", "rightLeg", "rightHandIndex1", "leftForeArm", "rightForeArm", "neck",
              "rightToeBase", "spine", "leftUpLeg", "eyeballs", "leftHand", "hips"]


def save_safetensors(path, tensors):
    """A numpy-only safetensors writer (tests/reference/st_io.py needs torch)."""
    names = {np.dtype(np.float32): "F32", np.dtype(np.float64): "F64", np.dtype(np.int64): "I64",
             np.dtype(np.int32): "I32"}
    header, blobs, offset = {}, [], 0
    for name, a in tensors.items():
        a = np.asarray(a)
        blob = np.ascontiguousarray(a).tobytes()
        header[name] = {"dtype": names[a.dtype], "shape": list(a.shape), "data_offsets": [offset, offset + len(blob)]}
        blobs.append(blob)
        offset += len(blob)
    h = json.dumps(header).encode()
    h += b" " * ((8 - len(h) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(h)) + h + b"".join(blobs))


def tube(rng):
    """Vertices [V, 3] and outward faces [F, 3] of the closed tube, and each ring's vertex ids."""
    rings = 2 * HAND_RINGS + MID_RINGS
    theta = 2 * np.pi * np.arange(RING) / RING
    verts, ring_ids = [np.array([[-0.02, 0.0, 0.0]])], []  # the left fingertip first
    for i in range(rings):
        r = 0.03 + 0.01 * np.sin(i / 5.0)
        ring = np.stack([np.full(RING, 0.01 * i), r * np.cos(theta), r * np.sin(theta)], axis=1)
        verts.append(ring)
        ring_ids.append(1 + RING * i + np.arange(RING))
    verts.append(np.array([[0.01 * rings + 0.02, 0.0, 0.0]]))
    v = np.concatenate(verts) + rng.normal(scale=1e-3, size=(1 + RING * rings + 1, 3))
    left_tip, right_tip = 0, len(v) - 1
    faces = []
    for k in range(RING):
        k1 = (k + 1) % RING
        faces.append([left_tip, ring_ids[0][k1], ring_ids[0][k]])
        faces.append([right_tip, ring_ids[-1][k], ring_ids[-1][k1]])
        for i in range(rings - 1):
            a, b = ring_ids[i][k], ring_ids[i][k1]
            c, d = ring_ids[i + 1][k], ring_ids[i + 1][k1]
            faces += [[a, b, d], [a, d, c]]
    return v, np.array(faces, dtype=np.int64), ring_ids, left_tip, right_tip


def make_model(seed, posedirs_dtype=np.float64):
    """(npz entries, hand ids, segmentation, anchors) of a random model."""
    rng = np.random.default_rng(seed)
    v, faces, rings, left_tip, right_tip = tube(rng)
    nv = len(v)
    left = np.concatenate([[left_tip], np.concatenate(rings[:HAND_RINGS])])
    right = np.concatenate([np.concatenate(rings[-HAND_RINGS:]), [right_tip]])
    assert len(left) == MANO and len(right) == MANO

    # Segmentation: the hand's palm rings (at the wrist) are {side}Hand, the rest {side}HandIndex1;
    # the middle rings go, from each hand inwards, to forearm, arm and then the torso sets; every
    # other real part name gets a few leftover vertices.
    mid = rings[HAND_RINGS:HAND_RINGS + MID_RINGS]
    seg = {"leftHand": np.concatenate(rings[HAND_RINGS - 15:HAND_RINGS]),
           "leftHandIndex1": np.concatenate([[left_tip], np.concatenate(rings[:HAND_RINGS - 15])]),
           "rightHand": np.concatenate(rings[-HAND_RINGS:-HAND_RINGS + 15]),
           "rightHandIndex1": np.concatenate([np.concatenate(rings[-HAND_RINGS + 15:]), [right_tip]]),
           "leftForeArm": np.concatenate(mid[0:2]), "leftArm": mid[2], "rightForeArm": np.concatenate(mid[-2:]),
           "rightArm": mid[-3], "hips": mid[3], "spine": mid[4], "spine1": mid[5], "spine2": mid[6]}
    rest = np.concatenate(mid[7:-3])
    others = [n for n in PART_NAMES if n not in seg]
    for i, name in enumerate(others):
        seg[name] = rest[i::len(others)]
    # The real file repeats the wrist ring in the forearm (the reference's bracelet is their overlap).
    seg["leftForeArm"] = np.concatenate([seg["leftForeArm"], rings[HAND_RINGS - 1]])
    seg["rightForeArm"] = np.concatenate([seg["rightForeArm"], rings[-HAND_RINGS]])

    hand_ids = {"left_hand": rng.permutation(left), "right_hand": rng.permutation(right)}
    anchors = {"anchor_indices": np.sort(rng.choice(MANO, 30, replace=False)),
               "closest_anchor_per_vertex": rng.integers(0, 30, MANO)}

    # Dense J_regressor: each joint a convex combination of a few dozen vertices.
    jreg = np.zeros((JOINTS, nv))
    for j in range(JOINTS):
        ids = rng.choice(nv, 30, replace=False)
        jreg[j, ids] = rng.random(30)
        jreg[j] /= jreg[j].sum()
    # Sparse skin weights, 1-4 joints per vertex; some vertices use the jaw and eyes (22-24).
    weights = np.zeros((nv, JOINTS))
    for i in range(nv):
        js = rng.choice(JOINTS, rng.integers(1, 5), replace=False)
        if i % 7 == 0:
            js[0] = 22 + i % 3
        weights[i, js] = rng.random(len(js)) + 0.05
    weights /= weights.sum(axis=1, keepdims=True)
    kintree = np.array([PARENTS, list(range(JOINTS))], dtype=np.int64)
    kintree[0, 0] = 4294967295
    npz = {
        "v_template": v, "f": faces.astype(np.uint32), "J_regressor": jreg, "weights": weights,
        "kintree_table": kintree,
        "shapedirs": rng.normal(scale=1e-2, size=(nv, 3, 20)),
        "posedirs": rng.normal(scale=1e-2, size=(nv, 3, 486)).astype(posedirs_dtype),
        # Keys the loader must ignore: the PCA hand mean (flat_hand_mean=True) and pickled objects.
        "hands_meanl": rng.normal(size=45), "hands_meanr": rng.normal(size=45),
        "hands_componentsl": rng.normal(size=(45, 45)), "hands_componentsr": rng.normal(size=(45, 45)),
        "joint2num": np.array({"pelvis": 0}, dtype=object),
    }
    return npz, hand_ids, seg, anchors


def write_json(path, d):
    with open(path, "w") as f:
        json.dump({k: np.asarray(x).tolist() for k, x in d.items()}, f)


def write_model(d, seed, posedirs_dtype=np.float64, compressed=True):
    os.makedirs(d, exist_ok=True)
    npz, hand_ids, seg, anchors = make_model(seed, posedirs_dtype)
    (np.savez_compressed if compressed else np.savez)(os.path.join(d, "model.npz"), **npz)
    write_json(os.path.join(d, "hand_ids.json"), hand_ids)
    write_json(os.path.join(d, "segmentation.json"), seg)
    write_json(os.path.join(d, "anchors.json"), anchors)
    with open(os.path.join(d, "hand_ids.pkl"), "wb") as f:  # as MANO_SMPLX_vertex_ids.pkl stores them
        pickle.dump(hand_ids, f, protocol=2)
    return npz, hand_ids, seg, anchors


# --- SMPL-X's LBS, written as smplx/lbs.py computes it ---------------------------------------------

def batch_rodrigues(rot_vecs):
    angle = np.linalg.norm(rot_vecs + 1e-8, axis=1, keepdims=True)
    rot_dir = rot_vecs / angle
    cos, sin = np.cos(angle)[:, :, None], np.sin(angle)[:, :, None]
    rx, ry, rz = rot_dir[:, 0], rot_dir[:, 1], rot_dir[:, 2]
    zeros = np.zeros_like(rx)
    K = np.stack([zeros, -rz, ry, rz, zeros, -rx, -ry, rx, zeros], axis=1).reshape(-1, 3, 3)
    return np.eye(3)[None] + sin * K + (1 - cos) * K @ K


def batch_rigid_transform(rot_mats, joints, parents):
    """rot_mats [B, J, 3, 3], joints [B, J, 3] -> posed joints [B, J, 3], relative transforms [B, J, 4, 4]."""
    B, J = rot_mats.shape[:2]
    rel = joints.copy()
    rel[:, 1:] -= joints[:, parents[1:]]
    mats = np.zeros((B, J, 4, 4))
    mats[:, :, :3, :3] = rot_mats
    mats[:, :, :3, 3] = rel
    mats[:, :, 3, 3] = 1
    chain = [mats[:, 0]]
    for i in range(1, J):
        chain.append(chain[parents[i]] @ mats[:, i])
    transforms = np.stack(chain, axis=1)
    posed = transforms[:, :, :3, 3].copy()
    jh = np.concatenate([joints, np.zeros((B, J, 1))], axis=2)[..., None]
    rel_t = transforms.copy()
    rel_t[:, :, :3, 3] -= (transforms @ jh)[:, :, :3, 0]
    return posed, rel_t


def smplx_forward(npz, full_pose, transl):
    """full_pose [B, 55, 3] axis-angle (smplx's order), transl [B, 3], betas = expression = 0.
    Returns vertices [B, V, 3], joints [B, 55, 3], rot_mats [B, 55, 3, 3], rest joints [55, 3]."""
    B = full_pose.shape[0]
    v_template = npz["v_template"]
    nb = npz["shapedirs"].shape[2]
    v_shaped = v_template + np.einsum("l,mkl->mk", np.zeros(nb), npz["shapedirs"])
    J = npz["J_regressor"] @ v_shaped
    rot_mats = batch_rodrigues(full_pose.reshape(-1, 3)).reshape(B, JOINTS, 3, 3)
    pose_feature = (rot_mats[:, 1:] - np.eye(3)).reshape(B, -1)
    posedirs = npz["posedirs"].astype(np.float64).reshape(-1, 486).T
    v_posed = v_shaped[None] + (pose_feature @ posedirs).reshape(B, -1, 3)
    parents = np.array(PARENTS)
    posed_joints, A = batch_rigid_transform(rot_mats, np.repeat(J[None], B, axis=0), parents)
    T = np.einsum("vj,bjk->bvk", npz["weights"], A.reshape(B, JOINTS, 16)).reshape(B, -1, 4, 4)
    vh = np.concatenate([v_posed, np.ones(v_posed.shape[:2] + (1,))], axis=2)
    verts = (T @ vh[..., None])[:, :, :3, 0]
    return verts + transl[:, None], posed_joints + transl[:, None], rot_mats, J


# --- unit-test fixtures ---------------------------------------------------------------------------

def npy_header(descr, shape_text, fortran="False", version=1):
    h = "{'descr': '%s', 'fortran_order': %s, 'shape': %s, }" % (descr, fortran, shape_text)
    magic = b"\x93NUMPY" + bytes([version, 0])
    size_len = 2 if version == 1 else 4
    pad = (-(len(magic) + size_len + len(h) + 1)) % 64
    h = (h + " " * pad + "\n").encode()
    return magic + (struct.pack("<H", len(h)) if version == 1 else struct.pack("<I", len(h))) + h


def write_npy_fixtures(d):
    """Arrays whose C-order values are 0.5 * arange for floats and arange (+ 1e10 for 64-bit ints,
    which do not fit 32 bits) for integers, every dtype in both orders, and the refused kinds."""
    os.makedirs(d, exist_ok=True)
    ok = {}
    for name, dt in [("f8", "<f8"), ("f4", "<f4"), ("i8", "<i8"), ("i4", "<i4"), ("u8", "<u8"), ("u4", "<u4")]:
        a = np.arange(24).reshape(2, 3, 4)
        a = (0.5 * a) if dt[1] == "f" else a
        a = a.astype(dt)
        ok[name + "_c"] = a
        ok[name + "_f"] = np.asfortranarray(a)
    ok["big_i8"] = np.array([1, 10_000_000_000, -3], dtype="<i8")
    ok["scalar"] = np.array(2.5)
    ok["empty"] = np.zeros((0, 3))
    ok["vector"] = np.arange(5, dtype="<i4")
    ok["fortran_2d"] = np.asfortranarray(np.arange(12.0).reshape(3, 4))
    for name, a in ok.items():
        np.save(os.path.join(d, name + ".npy"), a)
    with open(os.path.join(d, "v2.npy"), "wb") as f:
        np.lib.format.write_array(f, ok["f8_c"], version=(2, 0))
    with open(os.path.join(d, "v3.npy"), "wb") as f:
        np.lib.format.write_array(f, ok["f8_c"], version=(3, 0))
    # Python 2 numpy wrote shapes with long literals.
    with open(os.path.join(d, "py2.npy"), "wb") as f:
        f.write(npy_header("<f8", "(2L, 3L)") + np.arange(6.0).tobytes())
    np.save(os.path.join(d, "object.npy"), np.array([{"a": 1}, None], dtype=object))
    np.save(os.path.join(d, "big_endian.npy"), np.arange(3, dtype=">f8"))
    np.save(os.path.join(d, "structured.npy"), np.zeros(2, dtype=[("x", "<f4"), ("y", "<i4")]))
    np.save(os.path.join(d, "unicode.npy"), np.array(["ab", "c"]))
    np.save(os.path.join(d, "bool.npy"), np.array([True, False]))

    arrays = {"a": ok["f8_c"], "b": ok["i4_f"], "c": ok["vector"]}
    np.savez(os.path.join(d, "stored.npz"), **arrays)
    np.savez_compressed(os.path.join(d, "deflated.npz"), **arrays)
    # One archive with both kinds of entry and a non-.npy member, written by zipfile directly.
    with zipfile.ZipFile(os.path.join(d, "mixed.npz"), "w") as z:
        for key, a, kind in [("a", ok["f8_c"], zipfile.ZIP_STORED), ("b", ok["i4_f"], zipfile.ZIP_DEFLATED)]:
            z.writestr(key + ".npy", _npy_bytes(a), compress_type=kind)
        z.writestr("README.txt", "not an array")
    np.savez(os.path.join(d, "pickled.npz"), good=ok["f8_c"], obj=np.array({"x": 1}, dtype=object))
    # A stored entry with one payload byte flipped: the CRC check must catch it.
    good = _npy_bytes(ok["f8_c"])
    with zipfile.ZipFile(os.path.join(d, "corrupt.npz"), "w") as z:
        z.writestr("a.npy", good, compress_type=zipfile.ZIP_STORED)
    raw = bytearray(open(os.path.join(d, "corrupt.npz"), "rb").read())
    pos = raw.find(good) + len(good) - 1
    raw[pos] ^= 0xFF
    open(os.path.join(d, "corrupt.npz"), "wb").write(bytes(raw))
    with open(os.path.join(d, "not_a_zip.npz"), "wb") as f:
        f.write(b"this is not a zip archive at all" * 4)


def _npy_bytes(a):
    buf = io.BytesIO()
    np.lib.format.write_array(buf, a)
    return buf.getvalue()


# Small models (the npz checks fail before any JSON is read) with one defect each.
BROKEN = ["missing_posedirs", "posedirs_shape", "weights_pickled", "f_out_of_range", "f_floating",
          "kintree_parent", "weights_sum", "weights_negative", "jreg_shape", "v_template_shape"]


def write_broken(d):
    os.makedirs(d, exist_ok=True)
    rng = np.random.default_rng(1)
    nv = 40
    weights = rng.random((nv, JOINTS))
    weights /= weights.sum(axis=1, keepdims=True)
    kintree = np.array([PARENTS, list(range(JOINTS))]).astype(np.uint32)  # the root becomes 4294967295
    base = {"v_template": rng.normal(size=(nv, 3)), "f": rng.integers(0, nv, (30, 3)),
            "J_regressor": rng.random((JOINTS, nv)), "weights": weights, "kintree_table": kintree,
            "posedirs": rng.normal(size=(nv, 3, 486))}
    for name in BROKEN:
        m = dict(base)
        if name == "missing_posedirs":
            del m["posedirs"]
        elif name == "posedirs_shape":
            m["posedirs"] = m["posedirs"].reshape(nv * 3, 486)
        elif name == "weights_pickled":
            m["weights"] = np.array([None] * nv, dtype=object)
        elif name == "f_out_of_range":
            m["f"] = m["f"].copy()
            m["f"][7, 1] = nv
        elif name == "f_floating":
            m["f"] = m["f"].astype(np.float64)
        elif name == "kintree_parent":
            m["kintree_table"] = kintree.copy()
            m["kintree_table"][0, 13] = 12  # a collar under the neck: the visualisation tree, not SMPL-X's
        elif name == "weights_sum":
            m["weights"] = weights.copy()
            m["weights"][5] *= 1.1
        elif name == "weights_negative":
            m["weights"] = weights.copy()
            m["weights"][3, 0] -= 0.5
            m["weights"][3, 1] += 0.5
        elif name == "jreg_shape":
            m["J_regressor"] = m["J_regressor"][:52]
        elif name == "v_template_shape":
            m["v_template"] = m["v_template"][:, :2]
        np.savez(os.path.join(d, name + ".npz"), **m)


def main():
    cmd, d = sys.argv[1], sys.argv[2]
    seed = int(sys.argv[sys.argv.index("--seed") + 1]) if "--seed" in sys.argv else 0
    if cmd == "model":
        write_model(d, seed, np.float32, compressed=False)  # the parity twin's is float64, deflated
    elif cmd == "npy":
        write_npy_fixtures(d)
    elif cmd == "broken":
        write_broken(d)
    else:
        raise SystemExit("unknown command " + cmd)


if __name__ == "__main__":
    main()
