"""PyTorch twin of nn::AdamW: torch.optim.AdamW (single-tensor path, amsgrad off) on a small random
parameter set, with given gradients per step and a learning rate that changes mid-run (a schedule).

Writes param.<name> (initial values; param.bn.running_mean is a buffer the optimiser never sees),
config.* (hyper-parameters), lr.<k>, grad.<k>.<name> and after.<k>.<name> (parameters after step k,
k = 1..steps), and the final state.exp_avg.<name>, state.exp_avg_sq.<name>, state.step.
Usage: twin_optim.py --out FILE [--seed S] [--dtype float32|float64] [--steps N]
"""
import torch

import st_io
import twin_common as tc

SHAPES = {"enc.weight": (4, 5), "enc.bias": (4,), "head.weight": (3, 2, 2), "gain": ()}
LR, BETAS, EPS, WEIGHT_DECAY = 1e-2, (0.9, 0.99), 1e-8, 0.1


def main():
    ap = tc.parser()
    ap.add_argument("--steps", type=int, default=5)
    args = ap.parse_args()
    tc.setup(args.seed)
    dtype = getattr(torch, args.dtype)
    params = {n: torch.randn(s, dtype=dtype).requires_grad_() for n, s in SHAPES.items()}
    out = {"param." + n: p.detach().clone() for n, p in params.items()}
    out["param.bn.running_mean"] = torch.randn(3, dtype=dtype)
    opt = torch.optim.AdamW(params.values(), lr=LR, betas=BETAS, eps=EPS, weight_decay=WEIGHT_DECAY,
                            foreach=False)
    out.update({"config.lr": torch.tensor(LR, dtype=torch.float64),
                "config.beta1": torch.tensor(BETAS[0], dtype=torch.float64),
                "config.beta2": torch.tensor(BETAS[1], dtype=torch.float64),
                "config.eps": torch.tensor(EPS, dtype=torch.float64),
                "config.weight_decay": torch.tensor(WEIGHT_DECAY, dtype=torch.float64)})
    for k in range(1, args.steps + 1):
        lr = LR if k <= 2 else LR * 0.5 ** (k - 2)
        for group in opt.param_groups:
            group["lr"] = lr
        out["lr.%d" % k] = torch.tensor(lr, dtype=torch.float64)
        for n, p in params.items():
            # Gradients of very different magnitudes (eps matters for the tiny ones), one exact zero.
            scale = {"enc.weight": 1.0, "enc.bias": 1e-6, "head.weight": 1e3, "gain": 0.3}[n]
            g = scale * torch.randn(SHAPES[n], dtype=dtype)
            if n == "enc.weight":
                g[0, 0] = 0.0
            p.grad = g
            out["grad.%d.%s" % (k, n)] = g.clone()
        opt.step()
        out.update({"after.%d.%s" % (k, n): p.detach().clone() for n, p in params.items()})
    for n, p in params.items():
        state = opt.state[p]
        out["state.exp_avg." + n] = state["exp_avg"]
        out["state.exp_avg_sq." + n] = state["exp_avg_sq"]
    out["state.step"] = torch.tensor(args.steps, dtype=torch.int64)
    st_io.save(args.out, out, {"torch": torch.__version__})


if __name__ == "__main__":
    main()
