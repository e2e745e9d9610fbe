"""The PyTorch half of scripts/bench-denoiser: times the reference implementation's way of running
one classifier-free-guided CPHOI call (eager stock modules, no K/V cache, weights frozen, cond and
uncond batched, gradient only to x_t) on the weights and inputs our side wrote, and checks that it
computes the same x0 and d x_t. Prints one JSON object.

Usage: /usr/bin/python3 scripts/bench_denoiser_torch.py FILE --threads 2 --reps 10
"""
import argparse
import json
import os
import resource
import sys
import time

import torch

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "reference"))
import st_io  # noqa: E402
from twin_cphoi import CphoiTwin  # noqa: E402


def blas_library():
    """The BLAS that libblas.so.3 resolves to in this process (Debian's torch uses whatever is selected)."""
    torch.ones(64, 64) @ torch.ones(64, 64)
    with open("/proc/self/maps") as f:
        libs = {line.split()[-1] for line in f if "blas" in line.lower() and line.strip().endswith(".so.3")
                or "openblas" in line.lower()}
    return sorted(p for p in libs if p.startswith("/"))


def median_ms(fn, reps):
    fn()
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        ts.append((time.perf_counter() - t0) * 1e3)
    ts.sort()
    return ts[len(ts) // 2], ts[0]


def rel(a, b):
    return float((a - b).abs().max() / b.abs().max())


class Bench:
    """The twin with the weights, inputs and cotangent that our side (hoidini-bench denoiser) wrote to a
    file; frozen and in eval mode, as the reference samples."""

    def __init__(self, path):
        tensors, meta = st_io.load(path)
        self.tensors = tensors
        self.cfg = json.loads(meta["config"])
        self.scale = float(meta["guidance"])
        self.model = CphoiTwin(self.cfg)
        state = {k[len("param."):]: torch.from_numpy(v) for k, v in tensors.items() if k.startswith("param.")}
        missing, unexpected = self.model.load_state_dict(state, strict=False)
        assert not missing, missing
        # Per job, not per call: the object encoder's output (obj_emb) and the text features are inputs.
        assert all(k.startswith(("object_encoder.", "text_encoder.")) for k in unexpected), unexpected
        self.model.eval()
        for p in self.model.parameters():
            p.requires_grad_(False)
        self.inputs = {k[len("input."):]: torch.from_numpy(v) for k, v in tensors.items() if k.startswith("input.")}
        self.batch, length = self.inputs["text"].shape[:2]
        self.pad = torch.zeros(self.batch, length, dtype=torch.bool)
        self.cot = torch.from_numpy(tensors["cotangent.x0"])

    def guided(self, x, t):
        """x0 of one guided call at timestep t (a tensor [batch])."""
        i = self.inputs
        return self.model.guided(x, i["prefix"], t, i["tfm"], i["obj_emb"], i["points"], i["text"], self.pad,
                                 self.scale)


def setup(default_reps):
    """FILE --threads N --reps R; sets torch's threads and loads the file. Returns (args, Bench)."""
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--reps", type=int, default=default_reps)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    return args, Bench(args.file)


def main():
    args, bench = setup(10)
    tensors, t, b, cot = bench.tensors, bench.inputs, bench.batch, bench.cot

    def call(grad):
        x = t["x_t"].clone().requires_grad_(grad)
        x0 = bench.guided(x, t["t"].expand(b))
        if grad:
            (x0 * cot).sum().backward()
        return x0, x.grad

    fb, fb_min = median_ms(lambda: call(True), args.reps)
    with torch.no_grad():
        fw, fw_min = median_ms(lambda: call(False), args.reps)
    x0, dx = call(True)
    print(json.dumps({
        "side": "torch", "torch": torch.__version__, "threads": torch.get_num_threads(),
        "blas": blas_library(), "forward_ms": fw, "forward_min_ms": fw_min,
        "forward_backward_ms": fb, "forward_backward_min_ms": fb_min,
        "x0_rel_diff_vs_ours": rel(torch.from_numpy(tensors["output.x0"]), x0.detach()),
        "dxt_rel_diff_vs_ours": rel(torch.from_numpy(tensors["grad.input.x_t"]), dx),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))


if __name__ == "__main__":
    main()
