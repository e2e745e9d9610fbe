"""The PyTorch half of scripts/bench-dno: one DNO step's network work as the reference runs it: the
whole T-step DDIM chain with classifier-free guidance (eager stock modules, weights frozen, cond and
uncond batched), the loss sum(cotangent * sample) on its output features and the backward into the
noise z. Same weights and inputs as our side (hoidini-bench denoiser wrote them); checks that both
compute the same sample and gradient. Prints one JSON object.

Usage: /usr/bin/python3 scripts/bench_dno_torch.py FILE --threads 2 --reps 3
"""
import json
import os
import resource
import sys

import torch

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "reference"))
sys.path.insert(0, HERE)
from bench_denoiser_torch import blas_library, median_ms, rel, setup  # noqa: E402
from twin_ddim import ddim  # noqa: E402


def main():
    args, bench = setup(3)
    tensors, cfg = bench.tensors, bench.cfg

    def denoise(x, step):
        return bench.guided(x, torch.full((bench.batch,), step, dtype=torch.long))

    def dno_step():
        z = bench.inputs["x_t"].clone().requires_grad_(True)
        out = ddim(denoise, z, cfg["diffusion_steps"])
        (out * bench.cot).sum().backward()
        return out, z.grad

    ms, ms_min = median_ms(dno_step, args.reps)
    out, dz = dno_step()
    print(json.dumps({
        "side": "torch", "torch": torch.__version__, "threads": torch.get_num_threads(), "blas": blas_library(),
        "dno_step_ms": ms, "dno_step_min_ms": ms_min,
        "out_rel_diff_vs_ours": rel(torch.from_numpy(tensors["output.chain"]), out.detach()),
        "dz_rel_diff_vs_ours": rel(torch.from_numpy(tensors["grad.chain.z"]), dz),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}))


if __name__ == "__main__":
    main()
