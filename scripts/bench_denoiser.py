"""Runs both halves of the denoiser benchmark for each config and prints a table (see bench-denoiser)."""
import argparse
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def run_json(cmd, env=None):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, env=env).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--reps", type=int, default=10)
    args = ap.parse_args()
    env = dict(os.environ, OMP_NUM_THREADS=str(args.threads))
    ratio = None
    for config in ["small", "paper"]:
        path = os.path.join(args.work, f"denoiser_{config}.safetensors")
        ours = run_json([args.bin, "denoiser", "--config", config, "--out", path, "--threads", str(args.threads),
                         "--reps", str(args.reps)], env)
        torch = run_json(["/usr/bin/python3", os.path.join(HERE, "bench_denoiser_torch.py"), path,
                          "--threads", str(args.threads), "--reps", str(args.reps)], env)
        print(f"== {config} config: batch 1, classifier-free guidance (2 rows), {ours['memory_tokens']} memory tokens,"
              f" {args.threads} threads")
        print(f"   ours : SIMD {ours['simd']}")
        print(f"   torch: {torch['torch']}, {torch['threads']} threads, BLAS {', '.join(torch['blas']) or 'unknown'}")
        print(f"   {'':24}{'ours ms':>10}{'torch ms':>10}{'ratio':>8}")
        for key, name in [("forward_ms", "forward"), ("forward_backward_ms", "forward + backward x_t")]:
            r = torch[key] / ours[key]
            print(f"   {name:24}{ours[key]:10.2f}{torch[key]:10.2f}{r:8.2f}")
        print(f"   GEMM work per call: {ours['gflop_forward']:.2f} GFLOP forward + {ours['gflop_backward']:.2f} backward;"
              f" ours {ours['gflops_forward_backward']:.0f} GFLOP/s over the call, FMA peak {ours['fma_peak_gflops']:.0f}"
              f" GFLOP/s ({100 * ours['gflops_forward_backward'] / ours['fma_peak_gflops']:.0f}% of peak)")
        for g in ours["gemm"]:
            print(f"     gemm {g['gemm']:22} {g['shape']:>14}: {g['gflops']:6.0f} GFLOP/s"
                  f" ({100 * g['gflops'] / ours['fma_peak_gflops']:.0f}% of peak)")
        print(f"   peak RSS: ours {ours['peak_rss_mb']:.0f} MB (call arena {ours['call_arena_high_water_mb']:.0f} MB),"
              f" torch {torch['peak_rss_mb']:.0f} MB")
        print(f"   agreement with torch: x0 rel {torch['x0_rel_diff_vs_ours']:.2e}, d x_t rel {torch['dxt_rel_diff_vs_ours']:.2e}")
        # A speedup is only meaningful if both sides computed the same thing.
        worst = max(torch["x0_rel_diff_vs_ours"], torch["dxt_rel_diff_vs_ours"])
        if worst > 1e-3:
            sys.exit(f"bench-denoiser: ours and torch disagree (rel {worst:.2e} > 1e-3) at the {config} config")
        if config == "paper":
            ratio = torch["forward_backward_ms"] / ours["forward_backward_ms"]
    print(f"denoiser speedup vs torch: {ratio:.2f}")


if __name__ == "__main__":
    sys.exit(main())
