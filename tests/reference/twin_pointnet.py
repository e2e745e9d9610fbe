"""PyTorch twin of the PointNet++ object encoder (core/nn/pointnet2.h, spec 5.7).

The MLPs are torch.nn modules named as PyG's MLP (lins.{i}, norms.{i}.module); sampling, grouping and
interpolation are plain torch ops that follow torch-cluster and PyG (Debian has no PyG):
  FPS        ceil(ratio * n) in float32, a given start, then the farthest point (first on ties),
  radius     squared distance < r^2 in index (scan) order, at most max_neighbors,
  PointNetConv  max over the neighbours of local_nn([x_j, pos_j - pos_i]), no self loops added,
  knn_interpolate  k nearest by topk, w = 1 / clamp(d^2, 1e-16), sum(w x) / sum(w).
Writes the config (config.*), the FPS starts and every index set it computed (graph.*), param.*,
input.*, output.out, cotangent.out, grad.input.normals, grad.* and, with --train, the updated
running statistics (after.*).
Usage: twin_pointnet.py --config small|paper [--train] [--dtype float32|float64] --out FILE
"""
import torch
import torch.nn as nn

import st_io
import twin_common as tc

CONFIGS = {
    # Narrow widths and a low neighbour cap so that the cap is hit in a 96-point cloud.
    "small": dict(batch=2, points=96, out_dim=40, sa1=[16, 16, 32], sa2=[32, 32, 48], sa3=[48, 64, 96],
                  fp3=[48, 48], fp2=[48, 32], fp1=[32, 32], sa1_ratio=0.2, sa1_radius=0.2, sa2_ratio=0.25,
                  sa2_radius=0.4, max_neighbors=16, fp_k=3),
    "paper": dict(batch=2, points=512, out_dim=512, sa1=[64, 64, 128], sa2=[128, 128, 256],
                  sa3=[256, 512, 1024], fp3=[256, 256], fp2=[256, 128], fp1=[128, 128], sa1_ratio=0.2,
                  sa1_radius=0.2, sa2_ratio=0.25, sa2_radius=0.4, max_neighbors=64, fp_k=3),
}
WIDTHS = ["sa1", "sa2", "sa3", "fp3", "fp2", "fp1"]
RATIOS = ["sa1_ratio", "sa1_radius", "sa2_ratio", "sa2_radius"]
INTS = ["out_dim", "max_neighbors", "fp_k"]


class Norm(nn.Module):
    """PyG's BatchNorm wrapper: the torch module sits under `.module`."""

    def __init__(self, c):
        super().__init__()
        self.module = nn.BatchNorm1d(c, eps=1e-5, momentum=0.1)


class MLP(nn.Module):
    """PyG MLP defaults: Linear -> BatchNorm1d -> ReLU for all but the last layer, a plain last Linear."""

    def __init__(self, channels):
        super().__init__()
        self.lins = nn.ModuleList(nn.Linear(a, b) for a, b in zip(channels[:-1], channels[1:]))
        self.norms = nn.ModuleList(Norm(c) for c in channels[1:-1])
        self.act = nn.ReLU()

    def forward(self, x):
        for i, lin in enumerate(self.lins):
            x = lin(x)
            if i < len(self.norms):
                x = self.act(self.norms[i].module(x))
        return x


class Holder(nn.Module):
    def __init__(self, name, mlp):
        super().__init__()
        setattr(self, name, mlp)


class Encoder(nn.Module):
    def __init__(self, c):
        super().__init__()
        self.sa1_module = Holder("conv", Holder("local_nn", MLP([6] + c["sa1"])))
        self.sa2_module = Holder("conv", Holder("local_nn", MLP([c["sa1"][-1] + 3] + c["sa2"])))
        self.sa3_module = Holder("nn", MLP([c["sa2"][-1] + 3] + c["sa3"]))
        self.fp3_module = Holder("nn", MLP([c["sa3"][-1] + c["sa2"][-1]] + c["fp3"]))
        self.fp2_module = Holder("nn", MLP([c["fp3"][-1] + c["sa1"][-1]] + c["fp2"]))
        self.fp1_module = Holder("nn", MLP([c["fp2"][-1] + 3] + c["fp1"] + [c["out_dim"]]))


def sq_dist(pts, p):
    """Squared distances of the rows of pts to p, rounded term by term as the C++ side."""
    d = pts - p
    return d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2]


def fps_count(n, ratio):
    return int(torch.ceil(torch.tensor(float(n), dtype=torch.float32) * torch.tensor(ratio, dtype=torch.float32)))


def fps(pts, count, start):
    idx = [start]
    dist = sq_dist(pts, pts[start])
    for _ in range(1, count):
        i = int(torch.argmax(dist))
        idx.append(i)
        dist = torch.minimum(dist, sq_dist(pts, pts[i]))
    return torch.tensor(idx)


def radius(src, centers, r, cap):
    """CSR (offsets, neighbours) of every centre, in scan order."""
    offsets, nbrs = [0], []
    r2 = torch.tensor(r * r, dtype=src.dtype)
    for c in centers:
        found = torch.nonzero(sq_dist(src, c) < r2).flatten()[:cap]
        nbrs.append(found)
        offsets.append(offsets[-1] + len(found))
    return torch.tensor(offsets), torch.cat(nbrs)


def knn(src, dst, k):
    d = sq_dist(src[None, :, :], dst[:, None, :])
    dk, ik = torch.topk(d, k, dim=1, largest=False, sorted=True)
    return ik, 1.0 / torch.clamp(dk, min=1e-16)


def ellipsoid_cloud(n, axes, gen):
    """Points on an ellipsoid surface with their unit normals."""
    u = torch.randn(n, 3, generator=gen)
    u = u / u.norm(dim=1, keepdim=True)
    pos = u * axes
    nrm = pos / axes ** 2
    return pos, nrm / nrm.norm(dim=1, keepdim=True)


def build_graph(pos, c, starts1, starts2):
    """Sampling and neighbourhoods of the clouds pos (B, N, 3); indices local to their cloud."""
    B, N = pos.shape[:2]
    n1 = fps_count(N, c["sa1_ratio"])
    n2 = fps_count(n1, c["sa2_ratio"])
    k2, k1 = min(c["fp_k"], n2), min(c["fp_k"], n1)
    g = {k: [] for k in ["idx1", "idx2", "nbr1", "nbr2", "knn2", "knn1"]}
    off1, off2, w2, w1 = [torch.tensor([0])], [torch.tensor([0])], [], []
    for b in range(B):
        p0 = pos[b]
        i1 = fps(p0, n1, int(starts1[b]))
        p1 = p0[i1]
        i2 = fps(p1, n2, int(starts2[b]))
        p2 = p1[i2]
        o, nb = radius(p0, p1, c["sa1_radius"], c["max_neighbors"])
        off1.append(o[1:] + off1[-1][-1])
        g["nbr1"].append(nb)
        o, nb = radius(p1, p2, c["sa2_radius"], c["max_neighbors"])
        off2.append(o[1:] + off2[-1][-1])
        g["nbr2"].append(nb)
        ik, wk = knn(p2, p1, k2)
        g["knn2"].append(ik)
        w2.append(wk)
        ik, wk = knn(p1, p0, k1)
        g["knn1"].append(ik)
        w1.append(wk)
        g["idx1"].append(i1)
        g["idx2"].append(i2)
    graph = {k: torch.cat(v) for k, v in g.items()}
    graph["nbr1_offsets"], graph["nbr2_offsets"] = torch.cat(off1), torch.cat(off2)
    graph["starts1"], graph["starts2"] = starts1, starts2
    weights = (torch.cat(w2), torch.cat(w1))
    return graph, weights


def encode(m, pos, normals, graph, weights):
    """The encoder's forward: pos, normals (B, N, 3) -> per-point features (B, N, out_dim)."""
    B, N = pos.shape[:2]
    n1, n2 = len(graph["idx1"]) // B, len(graph["idx2"]) // B
    wt2, wt1 = weights

    # Global row indices over the concatenated batch.
    def cloud(n):
        return torch.arange(B).repeat_interleave(n)

    rows1 = cloud(n1) * N + graph["idx1"]              # level-1 points among level-0 rows
    rows2 = cloud(n2) * n1 + graph["idx2"]             # level-2 points among level-1 rows
    p0, x0 = pos.reshape(-1, 3), normals.reshape(-1, 3)
    p1 = p0[rows1]
    p2 = p1[rows2]

    def conv(mlp, x, p_src, p_dst, n_src, n_dst, offsets, nbr):
        counts = offsets[1:] - offsets[:-1]
        dst = torch.arange(B * n_dst).repeat_interleave(counts)
        src = (dst // n_dst) * n_src + nbr
        msg = mlp(torch.cat([x[src], p_src[src] - p_dst[dst]], dim=1))
        return torch.stack([msg[offsets[i]:offsets[i + 1]].max(dim=0).values for i in range(B * n_dst)])

    def interp(x, n_src, n_dst, idx, w):
        src = (torch.arange(B * n_dst) // n_dst)[:, None] * n_src + idx
        return (x[src] * w[..., None]).sum(1) / w.sum(1, keepdim=True)

    x1 = conv(m.sa1_module.conv.local_nn, x0, p0, p1, N, n1, graph["nbr1_offsets"], graph["nbr1"])
    x2 = conv(m.sa2_module.conv.local_nn, x1, p1, p2, n1, n2, graph["nbr2_offsets"], graph["nbr2"])
    h3 = m.sa3_module.nn(torch.cat([x2, p2], dim=1))
    x3 = h3.reshape(B, n2, -1).max(dim=1).values
    # FP3: k = 1 from the global point at the origin.
    w3 = 1.0 / torch.clamp(sq_dist(p2, torch.zeros(3, dtype=pos.dtype)), min=1e-16)[:, None]
    y3 = m.fp3_module.nn(torch.cat([x3[cloud(n2)] * w3 / w3, x2], dim=1))
    y2 = m.fp2_module.nn(torch.cat([interp(y3, n2, n1, graph["knn2"], wt2), x1], dim=1))
    return m.fp1_module.nn(torch.cat([interp(y2, n1, N, graph["knn1"], wt1), x0], dim=1)).reshape(B, N, -1)


def main():
    ap = tc.parser()
    ap.add_argument("--config", default="small", choices=sorted(CONFIGS))
    ap.add_argument("--train", action="store_true")
    args = ap.parse_args()
    tc.setup(args.seed)
    c = CONFIGS[args.config]
    B, N = c["batch"], c["points"]

    model = Encoder(c)
    tc.randomize(model)
    dtype = getattr(torch, args.dtype)
    model.to(dtype).train(args.train)
    before = {"param." + k: v.clone() for k, v in model.state_dict().items() if v.is_floating_point()}

    gen = torch.Generator().manual_seed(1000 + args.seed)
    # Object-sized clouds; the second is twice as large, so that its neighbourhoods stay under the cap.
    clouds = [ellipsoid_cloud(N, torch.tensor([0.25, 0.2, 0.15]) * (1 + b), gen) for b in range(B)]
    pos = torch.stack([p for p, _ in clouds]).to(dtype)
    normals = torch.stack([n for _, n in clouds]).to(dtype).requires_grad_()

    starts1 = torch.randint(0, N, (B,))
    starts2 = torch.randint(0, fps_count(N, c["sa1_ratio"]), (B,))
    graph, weights = build_graph(pos, c, starts1, starts2)
    out = encode(model, pos, normals, graph, weights)

    cot = torch.randn(out.shape).to(dtype)
    (cot * out).sum().backward()

    tensors = {"input.pos": pos, "input.normals": normals.detach(), "output.out": out.detach(),
               "cotangent.out": cot, "grad.input.normals": normals.grad}
    tensors.update({"graph." + k: v for k, v in graph.items()})
    tensors.update(tc.params_and_grads(model))
    tensors.update(before)
    if args.train:
        tensors.update({"after." + k: v for k, v in model.state_dict().items()
                        if k.endswith("running_mean") or k.endswith("running_var")})
    tensors.update({"config." + k: torch.tensor(c[k]) for k in WIDTHS + INTS})
    tensors.update({"config." + k: torch.tensor(c[k], dtype=torch.float64) for k in RATIOS})
    tensors["config.batch"], tensors["config.points"] = torch.tensor(B), torch.tensor(N)
    st_io.save(args.out, tensors, {"config": args.config, "train": str(args.train), "torch": torch.__version__})


if __name__ == "__main__":
    main()
