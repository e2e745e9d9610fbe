#!/usr/bin/python3
"""Renders the built-in body asset to PNG pictures for docs/ (run with Debian's /usr/bin/python3).

  scripts/render_body.py BODY.safetensors OUT_DIR [POSED.obj ...]

Writes OUT_DIR/builtin_body.png (front, side, back and top views), OUT_DIR/builtin_body_anchors.png
(both hands from the palm side, the 60 contact anchors numbered) and, given posed meshes (OBJ files
written by tests/unit/test_builtin_body with HOIDINI_POSE_DUMP set), OUT_DIR/builtin_body_poses.png.
Flat shading with a painter's sort: no OpenGL needed.
"""
import json
import struct
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

DTYPES = {"F32": np.float32, "I32": np.int32, "F64": np.float64, "I64": np.int64}


def read_safetensors(path):
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8 : 8 + n])
    meta = header.pop("__metadata__", {})
    base = 8 + n
    out = {}
    for name, r in header.items():
        a, b = r["data_offsets"]
        out[name] = np.frombuffer(data[base + a : base + b], dtype=DTYPES[r["dtype"]]).reshape(r["shape"])
    return out, meta


def read_obj(path):
    v, f = [], []
    for line in open(path):
        if line.startswith("v "):
            v.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("f "):
            f.append([int(x.split("/")[0]) - 1 for x in line.split()[1:4]])
    return np.array(v), np.array(f)


def draw(ax, V, F, R, title="", colors=None, edges=False, lim=None):
    """R's rows: screen right, screen up, toward the viewer."""
    P = V @ R.T
    tri = P[F]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-15
    order = np.argsort(tri[:, :, 2].mean(1))
    order = order[n[order, 2] > 0]
    light = np.array([0.35, 0.55, 0.75])
    light /= np.linalg.norm(light)
    shade = np.clip(n[order] @ light, 0, 1) * 0.7 + 0.25
    base = np.array([0.93, 0.76, 0.64]) if colors is None else colors[order]
    rgb = np.clip(base * shade[:, None], 0, 1)
    ax.add_collection(PolyCollection(tri[order][:, :, :2], facecolors=rgb,
                                     edgecolors=(0, 0, 0, 0.12) if edges else "none", linewidths=0.2))
    lo, hi = (P[:, :2].min(0), P[:, :2].max(0)) if lim is None else lim
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_title(title)
    ax.axis("off")
    return P


FRONT = np.array([[-1, 0, 0], [0, 0, 1], [0, 1, 0]], float)  # seen from +y (the body faces +y)
BACK = np.array([[1, 0, 0], [0, 0, 1], [0, -1, 0]], float)
RIGHT_SIDE = np.array([[0, 1, 0], [0, 0, 1], [1, 0, 0]], float)  # seen from +x (the body's right)
TOP = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1]], float)


def body_views(t, out):
    V, F = t["rest_vertices"].astype(float), t["faces"]
    fig, axs = plt.subplots(1, 4, figsize=(22, 8), gridspec_kw={"width_ratios": [1.9, 0.6, 1.9, 1.9]})
    draw(axs[0], V, F, FRONT, "front (facing +y)", edges=True)
    draw(axs[1], V, F, RIGHT_SIDE, "right side", edges=True)
    draw(axs[2], V, F, BACK, "back", edges=True)
    draw(axs[3], V, F, TOP, "top (+y up)", edges=True)
    h = V[:, 2].max() - V[:, 2].min()
    fig.suptitle(f"built-in body: {len(V)} vertices, {len(F)} faces, height {h:.3f} m", fontsize=14)
    plt.tight_layout()
    plt.savefig(f"{out}/builtin_body.png", dpi=70)
    plt.close(fig)


def anchor_views(t, meta, out):
    V, F = t["rest_vertices"].astype(float), t["faces"]
    J, anchors = t["rest_joints"], t["anchors"]
    names = meta.get("anchor_order", "").split(",")
    fig, axs = plt.subplots(1, 2, figsize=(18, 11))
    for side, ax in enumerate(axs):
        wx = J[20 + side, 0]
        sx = -1.0 if side == 0 else 1.0
        keep = sx * (V[:, 0] - wx) > -0.03
        faces = F[keep[F].all(1)]
        # Palm side up toward the viewer (from below), fingers pointing up the page.
        up = np.array([sx, 0, 0])
        toward = np.array([0, 0, -1.0])
        R = np.array([np.cross(up, toward), up, toward])
        P = draw(ax, V, faces, R, f"{'left' if side == 0 else 'right'} hand, palm side", edges=True,
                 lim=None)
        sel = V[keep] @ R.T
        lo, hi = sel[:, :2].min(0) - 0.005, sel[:, :2].max(0) + 0.005
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        for k in range(30):
            a = anchors[side * 30 + k]
            ax.plot(P[a, 0], P[a, 1], "o", color="crimson", markersize=6)
            ax.annotate(str(side * 30 + k), (P[a, 0], P[a, 1]), xytext=(4, 3), textcoords="offset points",
                        fontsize=10, color="navy", weight="bold")
    legend = "   ".join(f"{k}/{k + 30}: {n}" for k, n in enumerate(names))
    fig.text(0.5, 0.01, "\n".join([legend[i : i + 190] for i in range(0, len(legend), 190)]), ha="center",
             fontsize=9, wrap=True)
    fig.suptitle("built-in body contact anchors (left hand 0-29, right hand 30-59)", fontsize=14)
    plt.savefig(f"{out}/builtin_body_anchors.png", dpi=70)
    plt.close(fig)


def pose_views(objs, out):
    cols = 6
    rows = (len(objs) + cols - 1) // cols
    fig, axs = plt.subplots(2 * rows, cols, figsize=(3.2 * cols, 8 * rows))
    # From the front-right and from the right, so that arms in front of the body are seen.
    front_right = np.array([[-0.6, 0.8, 0], [0, 0, 1], [0.8, 0.6, 0]], float)
    for i, path in enumerate(objs):
        V, F = read_obj(path)
        name = path.rsplit("/", 1)[-1].removesuffix(".obj")
        r, c = 2 * (i // cols), i % cols
        draw(axs[r, c], V, F, front_right, name)
        draw(axs[r + 1, c], V, F, RIGHT_SIDE, "")
    for ax in np.ravel(axs):
        if not ax.collections:
            ax.axis("off")
    plt.tight_layout()
    plt.savefig(f"{out}/builtin_body_poses.png", dpi=55)
    plt.close(fig)


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    t, meta = read_safetensors(sys.argv[1])
    body_views(t, sys.argv[2])
    anchor_views(t, meta, sys.argv[2])
    if len(sys.argv) > 3:
        pose_views(sys.argv[3:], sys.argv[2])


if __name__ == "__main__":
    main()
