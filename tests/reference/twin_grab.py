"""numpy twin of the GRAB reader (core/data/grab_reader.h): a made-up sequence in GRAB's file layout
(pickled nested dicts, 120 fps), its meshes and a random model in the real SMPL-X layout
(smplx_synth.py), and what the reader must make of them, computed the reference's way (spec 12.2-12.4,
11.1): SMPL-X's LBS on every 6th frame with lhand/rhand fullpose as the hand poses, contacts pooled
per anchor region, local points = the rest position of the posed object vertex (v R + t) nearest to
each posed anchor vertex, the table corners posed at frame 0, the proximity cut with its last valid
frame kept. No GRAB or SMPL-X data: everything is random.

Usage:
  twin_grab.py case DIR --out FILE [--seed S] [--frames T] [--object NAME] [--intent NAME]
               [--clockwise-table] [--binary-table]
      DIR/smplx/{model.npz, hand_ids.json, segmentation.json, anchors.json}, DIR/raw/s1/<object>_<intent>_1.npz,
      DIR/meshes/{<object>.ply, table.ply}, DIR/prompts.csv; expectations to FILE
  twin_grab.py broken FLAT.npz DIR    flattened files with one defect each (BROKEN) in DIR
  twin_grab.py evil DIR               DIR/raw/s1/evil.npz, whose pickle calls os.system (must be refused)
"""
import argparse
import os
import sys

import numpy as np

import smplx_synth as ss

SMPLX52 = list(range(22)) + list(range(25, 55))
C = np.array([[-1.0, 0, 0], [0, 0, 1], [0, 1, 0]])  # SMPL-X frame -> body frame (smplx_loader.h)
TABLE_IDS = [15958, 3180, 2, 12765]
TABLE_FALLBACK = [5323, 8513, 21277, 18092]
TABLE_VERTICES = 21300
STRIDE = 6


def rodrigues(aa):
    """[N, 3] axis-angle -> [N, 3, 3], exactly (no epsilon)."""
    out = np.zeros((len(aa), 3, 3))
    for i, r in enumerate(aa):
        th = np.linalg.norm(r)
        k = r / th if th > 0 else np.zeros(3)
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        out[i] = np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K
    return out


def write_ply(path, verts, faces, binary):
    verts = np.asarray(verts, dtype="<f4")
    faces = np.asarray(faces, dtype="<i4")
    head = ("ply\nformat %s 1.0\ncomment made by twin_grab.py\nelement vertex %d\nproperty float x\n"
            "property float y\nproperty float z\nelement face %d\nproperty list uchar int vertex_indices\n"
            "end_header\n") % ("binary_little_endian" if binary else "ascii", len(verts), len(faces))
    with open(path, "wb") as f:
        f.write(head.encode())
        if binary:
            f.write(verts.tobytes())
            for t in faces:
                f.write(np.uint8(3).tobytes() + t.tobytes())
        else:
            f.write("".join("%r %r %r\n" % tuple(float(x) for x in v) for v in verts).encode())
            f.write("".join("3 %d %d %d\n" % tuple(t) for t in faces).encode())
    return verts.astype(np.float64)


def blob(rng):
    """A closed lumpy sphere (86 vertices, 168 faces) off the origin: the object."""
    rings, segs = 8, 12
    verts = [[0, 0, 1.0]]
    for i in range(1, rings):
        th = np.pi * i / rings
        for j in range(segs):
            ph = 2 * np.pi * j / segs
            verts.append([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
    verts.append([0, 0, -1.0])
    v = np.array(verts) * 0.05 * (1 + 0.2 * rng.random((len(verts), 1))) + [0.01, -0.02, 0.03]
    faces, last = [], len(verts) - 1
    ring = lambda i, j: 1 + (i - 1) * segs + j % segs
    for j in range(segs):
        faces.append([0, ring(1, j), ring(1, j + 1)])
        faces.append([last, ring(rings - 1, j + 1), ring(rings - 1, j)])
        for i in range(1, rings - 1):
            a, b, c, d = ring(i, j), ring(i, j + 1), ring(i + 1, j), ring(i + 1, j + 1)
            faces += [[a, c, d], [a, d, b]]
    return v, faces


def make_case(args):
    d = args.dir
    rng = np.random.default_rng(args.seed)
    npz, hand_ids, _, anchors = ss.write_model(os.path.join(d, "smplx"), args.seed)
    nv = len(npz["v_template"])
    T = args.frames
    s = np.arange(T) / (T - 1)

    # Body: walks up to the table (low y) and back, so the proximity cut keeps the middle.
    transl = np.stack([0.05 * np.sin(2 * np.pi * s), 0.6 + 0.5 * np.cos(2 * np.pi * s), 0.9 + 0 * s], 1)
    transl += rng.normal(scale=0.005, size=(T, 3))
    root = np.array([np.pi / 2, 0, 0]) + rng.normal(scale=0.2, size=(T, 3))  # SMPL-X's Y up to Z up
    body_pose = rng.normal(scale=0.3, size=(T, 63))
    lhand, rhand = rng.normal(scale=0.3, size=(T, 45)), rng.normal(scale=0.3, size=(T, 45))
    obj_t = transl + [0.3, 0.2, 0.1] + rng.normal(scale=0.01, size=(T, 3))
    obj_aa = 0.8 * np.stack([np.sin(3 * s), np.cos(2 * s), np.sin(s)], 1) + rng.normal(scale=0.05, size=(T, 3))
    # The table is posed at frame 0; later frames differ so that reading another one shows.
    table_t = np.tile([0.1, 0.9, 0.0], (T, 1))
    table_aa = np.tile([0.0, 0.0, 0.3], (T, 1))
    table_t[1:] += 0.05
    table_aa[1:, 2] = 0.5

    # Contacts: GRAB's part labels on random hand vertices, the right hand for longer than the left,
    # and labels elsewhere on the body that must be ignored.
    contact = np.zeros((T, nv), dtype=np.int8)
    for h, (lo, hi) in enumerate([(0.4, 0.6), (0.2, 0.8)]):
        ids = hand_ids["left_hand" if h == 0 else "right_hand"]
        on = (s > lo) & (s < hi)
        labels = rng.integers(1, 56, size=(T, len(ids))) * (rng.random((T, len(ids))) < 0.02)
        contact[:, ids] = labels * on[:, None]
    others = np.setdiff1d(np.arange(nv), np.concatenate(list(hand_ids.values())))
    contact[:, others[:20]] = rng.integers(1, 56, size=(T, 20))

    obj_v, obj_f = blob(rng)
    name = "%s_%s_1" % (args.object, args.intent)
    os.makedirs(os.path.join(d, "meshes"), exist_ok=True)
    # ascii: assimp skips whitespace bytes after end_header, so a binary file whose data starts with
    # 0x0a reads shifted (the table goes through our own PLY reader, which --binary-table tests).
    obj_rest = write_ply(os.path.join(d, "meshes", args.object + ".ply"), obj_v, obj_f, binary=False)

    table_v = np.stack([rng.uniform(-0.6, 0.6, TABLE_VERTICES), rng.uniform(-0.4, 0.4, TABLE_VERTICES),
                        rng.uniform(0.0, 0.7, TABLE_VERTICES)], 1)
    ccw = np.array([[-0.5, -0.3, 0.75], [0.5, -0.3, 0.75], [0.5, 0.3, 0.75], [-0.5, 0.3, 0.75]])
    if args.clockwise_table:
        table_v[TABLE_IDS] = ccw[::-1]
        table_v[TABLE_FALLBACK] = ccw
    else:
        table_v[TABLE_IDS] = ccw
    table_f = rng.integers(0, TABLE_VERTICES, size=(50, 3))
    table_rest = write_ply(os.path.join(d, "meshes", "table.ply"), table_v, table_f, binary=args.binary_table)

    seq = {
        "gender": np.array("neutral"), "sbj_id": np.array("s1"), "obj_name": np.array(args.object),
        "motion_intent": np.array(args.intent), "framerate": np.array(120.0), "n_frames": np.array(T),
        "n_comps": np.array(24),
        "body": {"params": {"transl": transl, "global_orient": root, "body_pose": body_pose,
                            "jaw_pose": rng.normal(size=(T, 3)), "leye_pose": rng.normal(size=(T, 3)),
                            "reye_pose": rng.normal(size=(T, 3)), "expression": rng.normal(size=(T, 10)),
                            # GRAB's PCA hand poses and stale fullpose: the reader must not use them.
                            "left_hand_pose": rng.normal(size=(T, 24)), "right_hand_pose": rng.normal(size=(T, 24)),
                            "fullpose": rng.normal(size=(T, 165)).astype(np.float32)},
                 "vtemp": "tools/subject_meshes/male/s1.ply"},
        "lhand": {"params": {"global_orient": rng.normal(size=(T, 3)), "hand_pose": rng.normal(size=(T, 24)),
                             "transl": rng.normal(size=(T, 3)), "fullpose": lhand},
                  "vtemp": "tools/subject_meshes/male/s1_lhand.ply"},
        "rhand": {"params": {"global_orient": rng.normal(size=(T, 3)), "hand_pose": rng.normal(size=(T, 24)),
                             "transl": rng.normal(size=(T, 3)), "fullpose": rhand},
                  "vtemp": "tools/subject_meshes/male/s1_rhand.ply"},
        "object": {"params": {"transl": obj_t, "global_orient": obj_aa},
                   "object_mesh": "tools/object_meshes/contact_meshes/%s.ply" % args.object},
        "table": {"params": {"transl": table_t, "global_orient": table_aa},
                  "table_mesh": "tools/object_meshes/contact_meshes/table.ply"},
        "contact": {"body": contact, "object": rng.integers(0, 3, size=(T, len(obj_v))).astype(np.int8)},
    }
    os.makedirs(os.path.join(d, "raw", "s1"), exist_ok=True)
    np.savez(os.path.join(d, "raw", "s1", name + ".npz"), **seq)  # dicts become pickled 0-d object arrays
    with open(os.path.join(d, "prompts.csv"), "w") as f:
        f.write('dp_ind,Prompt\ns1/%s.npz,"The person, in a prompt with a comma, holds a ""%s""."\n'
                's2/other_pass_1.npz,The person is passing a other.\n' % (name, args.object))

    # ---- what the reader must produce ----
    idx = np.arange(0, T, STRIDE)
    F = len(idx)
    pose = np.zeros((F, ss.JOINTS, 3))
    pose[:, 0] = root[idx]
    pose[:, 1:22] = body_pose[idx].reshape(F, 21, 3)
    pose[:, 25:40] = lhand[idx].reshape(F, 15, 3)
    pose[:, 40:55] = rhand[idx].reshape(F, 15, 3)
    verts, joints, rot, _ = ss.smplx_forward(npz, pose, transl[idx])
    pelvis = joints[:, 0]
    y = pelvis[:, 1]
    valid = np.where(y < 0.85 * y.max() + 0.15 * y.min())[0]
    first, last = valid[0], valid[-1]
    keep = np.arange(first, last + 1)  # the last valid frame included (spec 16.10 fixed)

    rot52 = rot[keep][:, SMPLX52]
    ours = np.einsum("ab,fjbc->fjac", C, rot52) @ C.T
    ours[:, 0] = rot52[:, 0] @ C.T

    mano = [np.asarray(hand_ids["left_hand"]), np.asarray(hand_ids["right_hand"])]
    ai = np.asarray(anchors["anchor_indices"])
    closest = np.asarray(anchors["closest_anchor_per_vertex"])
    labels = contact[idx][keep].astype(np.float64)
    contacts = []
    for h in range(2):
        hc = labels[:, mano[h]] > 0.0
        counts = np.stack([hc[:, closest == k].sum(1) for k in range(len(ai))], 1)
        contacts.append(counts > 0)
    contacts = np.concatenate(contacts, 1).astype(np.float64)

    R = rodrigues(obj_aa[idx][keep])
    t = obj_t[idx][keep]
    obj_world = np.einsum("vi,fij->fvj", obj_rest, R) + t[:, None]
    anchor_ids = np.concatenate([mano[h][ai] for h in range(2)])
    anchor_world = verts[keep][:, anchor_ids]
    dist = np.linalg.norm(anchor_world[:, :, None] - obj_world[:, None], axis=3)
    local_points = obj_rest[dist.argmin(axis=2)]

    TR = rodrigues(table_aa[:1])[0]
    ids = TABLE_FALLBACK if args.clockwise_table else TABLE_IDS
    table = table_rest[ids] @ TR + table_t[0]

    ss.save_safetensors(args.out, {
        "rot": ours, "trans": pelvis[keep], "joints": joints[keep][:, SMPLX52],
        "object_rot": np.transpose(R, (0, 2, 1)), "object_trans": t, "object_rest": obj_rest,
        "object_world": obj_world, "anchor_world": anchor_world, "contacts": contacts, "local_points": local_points, "table": table,
        "cut": np.array([first, last], dtype=np.int64), "source_frames": np.array([T], dtype=np.int64),
        "pelvis_y": y})


# Flattened files with one defect each: name -> edit of the flattened entries.
def _codes(s):
    return np.array([ord(c) for c in s], dtype="<u4")


BROKEN = {
    "missing_transl": lambda e: e.pop("body.params.transl"),
    "missing_contact": lambda e: e.pop("contact.body"),
    "body_pose_shape": lambda e: e.update({"body.params.body_pose": e["body.params.body_pose"][:, :60]}),
    "hand_frames": lambda e: e.update({"lhand.params.fullpose": e["lhand.params.fullpose"][:-1]}),
    "contact_vertices": lambda e: e.update({"contact.body": e["contact.body"][:, :-1]}),
    "framerate_25": lambda e: e.update({"framerate": np.array(25.0)}),
    "n_frames": lambda e: e.update({"n_frames": e["n_frames"] + 1}),
    "nan_pose": lambda e: e["body.params.body_pose"].__setitem__((3, 5), np.nan),
    "intent_float": lambda e: e.update({"motion_intent": np.array([1.5, 2.0])}),
    "unknown_object": lambda e: e.update({"object.object_mesh": _codes("tools/object_meshes/contact_meshes/teapot.ply")}),
    "version_2": lambda e: e.update({"flatten_version": np.array(2, dtype="<i4")}),
    "not_flattened": lambda e: e.pop("flatten_version"),
}


def make_broken(flat, d):
    os.makedirs(d, exist_ok=True)
    with np.load(flat) as z:
        good = {k: z[k].copy() for k in z.files}
    for name, edit in BROKEN.items():
        e = {k: v.copy() for k, v in good.items()}
        edit(e)
        np.savez(os.path.join(d, name + ".npz"), **e)


class Evil:
    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return os.system, ("touch " + self.marker,)


def make_evil(d):
    os.makedirs(os.path.join(d, "raw", "s1"), exist_ok=True)
    np.savez(os.path.join(d, "raw", "s1", "evil.npz"),
             body=np.array({"params": {"transl": Evil(os.path.join(d, "pwned"))}}, dtype=object))


def main():
    if sys.argv[1] == "broken":
        make_broken(sys.argv[2], sys.argv[3])
        return
    if sys.argv[1] == "evil":
        make_evil(sys.argv[2])
        return
    ap = argparse.ArgumentParser()
    ap.add_argument("cmd", choices=["case"])
    ap.add_argument("dir")
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--frames", type=int, default=237)
    ap.add_argument("--object", default="mug")
    ap.add_argument("--intent", default="drink")
    ap.add_argument("--clockwise-table", action="store_true")
    ap.add_argument("--binary-table", action="store_true")
    make_case(ap.parse_args())


if __name__ == "__main__":
    main()
