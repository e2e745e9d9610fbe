"""The PyTorch half of scripts/bench-dno: one DNO step's network work as the reference runs it: the
whole T-step DDIM chain with classifier-free guidance (eager stock modules, weights frozen, cond and
uncond batched), the loss sum(cotangent * sample) on its output features and the backward into the
noise z. Same weights and inputs as our side (hoidini-bench denoiser wrote them); checks that both
compute the same sample and gradient. Prints one JSON object.

Usage: /usr/bin/python3 scripts/bench_dno_torch.py FILE --threads 2 --reps 3
"""
import argparse
import json
import os
import resource
import sys

import torch

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "reference"))
sys.path.insert(0, HERE)
import st_io  # noqa: E402
from bench_denoiser_torch import blas_library, median_ms, rel  # noqa: E402
from twin_cphoi import CphoiTwin  # noqa: E402
from twin_ddim import ddim  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--reps", type=int, default=3)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    tensors, meta = st_io.load(args.file)
    cfg = json.loads(meta["config"])
    scale = float(meta["guidance"])
    model = CphoiTwin(cfg)
    state = {k[len("param."):]: torch.from_numpy(v) for k, v in tensors.items() if k.startswith("param.")}
    missing, unexpected = model.load_state_dict(state, strict=False)
    assert not missing, missing
    # Per job, not per step: the object encoder's output (obj_emb) and the text features are inputs.
    assert all(k.startswith(("object_encoder.", "text_encoder.")) for k in unexpected), unexpected
    model.eval()
    for p in model.parameters():
        p.requires_grad_(False)
    t = {k[len("input."):]: torch.from_numpy(v) for k, v in tensors.items() if k.startswith("input.")}
    b, length = t["text"].shape[:2]
    pad = torch.zeros(b, length, dtype=torch.bool)
    cot = torch.from_numpy(tensors["cotangent.x0"])

    def denoise(x, step):
        return model.guided(x, t["prefix"], torch.full((b,), step, dtype=torch.long), t["tfm"], t["obj_emb"],
                            t["points"], t["text"], pad, scale)

    def dno_step():
        z = t["x_t"].clone().requires_grad_(True)
        out = ddim(denoise, z, cfg["diffusion_steps"])
        (out * cot).sum().backward()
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
