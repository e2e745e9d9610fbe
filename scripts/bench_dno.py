"""Runs both halves of the DNO-step benchmark for each config and prints a table (see bench-dno)."""
import argparse
import os
import sys

from bench_denoiser import run_json

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--embedded", required=True, help="the embedded model file")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--reps", type=int, default=5)
    args = ap.parse_args()
    env = dict(os.environ, OMP_NUM_THREADS=str(args.threads))
    ratio = None
    for name, config in [("embedded", args.embedded), ("paper", "paper")]:
        path = os.path.join(args.work, f"dno_{name}.safetensors")
        ours = run_json([args.bin, "denoiser", "--config", config, "--out", path, "--threads", str(args.threads),
                         "--reps", str(args.reps)], env)
        torch = run_json(["/usr/bin/python3", os.path.join(HERE, "bench_dno_torch.py"), path,
                          "--threads", str(args.threads), "--reps", str(max(1, args.reps // 2))], env)
        store, recompute = ours["chain"]["store"], ours["chain"]["recompute"]
        print(f"== {name} config: one DNO step = {ours['chain_steps']}-step guided DDIM chain forward + backward to z,"
              f" batch 1 (2 CFG rows), {args.threads} threads")
        print(f"   ours : SIMD {ours['simd']}")
        print(f"   torch: {torch['torch']}, {torch['threads']} threads, BLAS {', '.join(torch['blas']) or 'unknown'}")
        print(f"   {'':28}{'ms':>10}{'steps/s':>9}{'vs torch':>10}{'memory MB':>11}")
        for label, ms, mem in [("ours, stored activations", store["forward_backward_ms"], store["arena_high_water_mb"]),
                               ("ours, recomputed", recompute["forward_backward_ms"], recompute["arena_high_water_mb"]),
                               ("torch (autograd)", torch["dno_step_ms"], torch["peak_rss_mb"])]:
            print(f"   {label:28}{ms:10.1f}{1000 / ms:9.2f}{torch['dno_step_ms'] / ms:10.2f}{mem:11.0f}")
        print("   (ours: arena high water; torch: peak RSS of the process)")
        print(f"   agreement with torch: sample rel {torch['out_rel_diff_vs_ours']:.2e},"
              f" d z rel {torch['dz_rel_diff_vs_ours']:.2e}")
        worst = max(torch["out_rel_diff_vs_ours"], torch["dz_rel_diff_vs_ours"])
        if worst > 1e-3:
            sys.exit(f"bench-dno: ours and torch disagree (rel {worst:.2e} > 1e-3) at the {name} config")
        if name == "paper":
            ratio = torch["dno_step_ms"] / store["forward_backward_ms"]
            print(f"   paper goal: <= 2 s per DNO step: ours {store['forward_backward_ms'] / 1000:.2f} s"
                  f" ({'met' if store['forward_backward_ms'] <= 2000 else 'NOT met'})")
    print(f"dno step speedup vs torch: {ratio:.2f}")


if __name__ == "__main__":
    sys.exit(main())
