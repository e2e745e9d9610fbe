#!/usr/bin/python3
"""Prompt adherence of a model, measured on `hoidini generate` outputs (docs/results.md):

  drink  the object comes within 15 cm of the head: the least distance, over the frames, from the head
         joint to the object's nearest vertex;
  hand   the hand a prompt names is the hand that carries the object: over the frames where the object
         is at least 3 cm above where it started, the wrist (left or right) nearer to the object's
         bounding-box centre on average; "none" when it is never lifted.

usage: scripts/measure_prompts.py --hoidini build/bin/hoidini --out DIR [--model FILE] [--seeds N]
                                  [--mode M]
--mode is generate's (default inference_only: the model's own samples, what the model card reports;
hoidini: the full method, ~4 min a generation at 215 frames). Prints a JSON summary; DIR keeps
every sample and summary.json.
"""
import argparse
import json
import os
import struct
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HEAD, LEFT_WRIST, RIGHT_WRIST = 15, 20, 21

DRINK = [("drink from the mug with the right hand", "mug"),
         ("take a sip from the can using the left hand", "can"),
         ("bring the bottle to the mouth with the right hand and drink", "bottle"),
         ("drink from the wine glass with the left hand", "wine_glass")]
LEFT = [("lift the mug with the left hand", "mug"),
        ("pick up the bottle using the left hand and put it back down", "bottle"),
        ("pour from the can with the left hand", "can"),
        ("shake the box with the left hand", "box")]


def ply_vertices(path):
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    assert "format binary_little_endian 1.0" in header, path
    n, props, in_vertex = 0, 0, False
    for line in header:
        w = line.split()
        if w[:2] == ["element", "vertex"]:
            n, in_vertex = int(w[2]), True
        elif w[:1] == ["element"]:
            in_vertex = False
        elif w[:2] == ["property", "float"] and in_vertex:
            props += 1
    return np.frombuffer(data[end:end + 4 * props * n], dtype="<f4").reshape(n, props)[:, :3].astype(np.float64)


def quat_matrix(q):  # (x, y, z, w) -> [F, 3, 3]
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                     np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                     np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)


def measure(sample, mesh):
    j = json.load(open(sample))
    joints = np.asarray(j["joint_positions"])
    rot = quat_matrix(np.asarray(j["object"]["quaternion"]))
    trans = np.asarray(j["object"]["translation"])
    verts = np.einsum("fij,vj->fvi", rot, mesh) + trans[:, None, :]
    head = np.linalg.norm(verts - joints[:, None, HEAD], axis=-1).min()
    centre = np.einsum("fij,j->fi", rot, 0.5 * (mesh.min(0) + mesh.max(0))) + trans
    lifted = verts[:, :, 2].min(1) > verts[0, :, 2].min() + 0.03
    hand = "none"
    if lifted.any():
        d_left = np.linalg.norm(joints[lifted, LEFT_WRIST] - centre[lifted], axis=-1).mean()
        d_right = np.linalg.norm(joints[lifted, RIGHT_WRIST] - centre[lifted], axis=-1).mean()
        hand = "left" if d_left < d_right else "right"
    return {"head_distance_m": float(head), "hand": hand, "lifted_frames": int(lifted.sum())}


def generate(args, prompt, obj, seed, frames, out):
    cmd = [args.hoidini, "generate", "--prompt", prompt, "--object", obj, "--seed", str(seed),
           "--frames", str(frames), "--mode", args.mode, "--out", out]
    if args.model:
        cmd += ["--model", args.model]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"measure_prompts: {' '.join(cmd)} failed: {r.stderr.strip()}")
    return os.path.join(out, "sample_0.json")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--hoidini", default=os.path.join(ROOT, "build/bin/hoidini"))
    p.add_argument("--model", default="")
    p.add_argument("--out", required=True)
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--frames", type=int, default=215)
    p.add_argument("--mode", default="inference_only")
    args = p.parse_args()
    os.makedirs(args.out, exist_ok=True)
    meshes = {}
    rows = []
    for kind, suite in (("drink", DRINK), ("left_hand", LEFT)):
        for prompt, obj in suite:
            if obj not in meshes:
                meshes[obj] = ply_vertices(os.path.join(ROOT, "assets/objects", obj + ".ply"))
            for seed in range(args.seeds):
                out = os.path.join(args.out, f"{kind}_{obj}_{seed}")
                m = measure(generate(args, prompt, obj, seed, args.frames, out), meshes[obj])
                m.update({"kind": kind, "prompt": prompt, "object": obj, "seed": seed})
                rows.append(m)
    drink = [r for r in rows if r["kind"] == "drink"]
    left = [r for r in rows if r["kind"] == "left_hand"]
    summary = {
        "drink": {"samples": len(drink), "within_15cm": sum(r["head_distance_m"] <= 0.15 for r in drink),
                  "median_head_distance_m": float(np.median([r["head_distance_m"] for r in drink]))},
        "left_hand": {"samples": len(left), "left": sum(r["hand"] == "left" for r in left),
                      "right": sum(r["hand"] == "right" for r in left),
                      "none": sum(r["hand"] == "none" for r in left)},
        "frames": args.frames, "mode": args.mode, "model": args.model or "default", "samples": rows}
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    print(json.dumps({k: v for k, v in summary.items() if k != "samples"}, indent=1))


if __name__ == "__main__":
    main()
