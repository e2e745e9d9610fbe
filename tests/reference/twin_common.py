"""Shared helpers of the PyTorch twins: deterministic setup, random parameters, gradient capture."""
import argparse

import torch



def setup(seed):
    torch.manual_seed(seed)
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)


def parser():
    p = argparse.ArgumentParser()
    p.add_argument("--out", required=True)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--dtype", default="float32", choices=["float32", "float64"])
    return p


def randomize(module, scale=0.1):
    """Perturbs every parameter and buffer so that no value sits at a trivial init (LN weight 1,
    bias 0, BN statistics 0/1)."""
    with torch.no_grad():
        for name, p in module.state_dict().items():
            if not p.is_floating_point():
                continue
            if name.endswith("running_var"):
                p.copy_(0.5 + torch.rand_like(p))
            elif name.endswith("running_mean"):
                p.copy_(0.2 * torch.randn_like(p))
            else:
                p.add_(scale * torch.randn_like(p))


def params_and_grads(module, prefix_param="param.", prefix_grad="grad."):
    out = {}
    for name, t in module.state_dict().items():
        if t.is_floating_point():
            out[prefix_param + name] = t
    for name, p in module.named_parameters():
        out[prefix_grad + name] = p.grad if p.grad is not None else torch.zeros_like(p)
    return out


def main_cases(cases):
    """The entry point of the twins that run one named case: --case NAME --out FILE [--seed S]."""
    import st_io
    ap = parser()
    ap.add_argument("--case", required=True)
    args = ap.parse_args()
    setup(args.seed)
    st_io.save(args.out, cases["case_" + args.case](), {"case": args.case, "torch": torch.__version__})
