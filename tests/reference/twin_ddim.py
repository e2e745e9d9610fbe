"""PyTorch twin of the DDIM sampler (spec 6.3) over CphoiTwin (twin_cphoi.py): the reference's
cosine schedule (betas_for_alpha_bar, float64 tables cast to float32 at use) and its ddim_sample
step (eta = 0) written the way gaussian_diffusion.py writes it:
  eps = (sqrt_recip_alphas_cumprod[t] x_t - x0) / sqrt_recipm1_alphas_cumprod[t]
  x_{t-1} = x0 sqrt(alphas_cumprod_prev[t]) + sqrt(1 - alphas_cumprod_prev[t]) eps
with classifier-free guidance (cond + uncond batched) at every step, t = T-1 .. 0, from a given z.
"""
import json
import math

import numpy as np
import torch

import st_io
import twin_common as tc
import twin_pointnet as tp
import twin_text as tt
from twin_cphoi import CphoiTwin, fixture_config


def cosine_schedule(steps, max_beta=0.999):
    f = lambda s: math.cos((s + 0.008) / 1.008 * math.pi / 2) ** 2
    betas = np.array([min(1 - f((i + 1) / steps) / f(i / steps), max_beta) for i in range(steps)], dtype=np.float64)
    alphas_cumprod = np.cumprod(1.0 - betas)
    return betas, alphas_cumprod


def extract(arr, t, like):
    """_extract_into_tensor: a float64 table entry, as float32, broadcast to like."""
    return torch.from_numpy(arr)[torch.full((like.shape[0],), t)].float().view(-1, 1, 1).expand_as(like)


def ddim(model_fn, z, steps):
    _, ac = cosine_schedule(steps)
    ac_prev = np.append(1.0, ac[:-1])
    sqrt_recip, sqrt_recipm1 = np.sqrt(1.0 / ac), np.sqrt(1.0 / ac - 1)
    x = z
    for t in range(steps - 1, -1, -1):
        x0 = model_fn(x, t)
        eps = (extract(sqrt_recip, t, x) * x - x0) / extract(sqrt_recipm1, t, x)
        ab_prev = extract(ac_prev, t, x)
        x = x0 * torch.sqrt(ab_prev) + torch.sqrt(1 - ab_prev) * eps
    return x0


def main():
    ap = tc.parser()
    args = ap.parse_args()
    tc.setup(args.seed)
    cfg = fixture_config("small")
    B, N, scale = 2, cfg["n_points"], 3.0
    obj = tp.Encoder(cfg["pointnet"])
    vocab = tt.build_vocab(tt.CORPUS, tt.MAX_SIZE)
    ct = cfg["compact_text"]
    text_enc = tt.CompactTextEncoder(len(vocab), ct["dim"], ct["layers"], ct["heads"], ct["ff"], ct["max_len"])
    model = CphoiTwin(cfg, obj, text_enc)
    tc.randomize(model, 0.1)
    model.eval()
    text_enc.train()  # dropout is 0; keeps nn.TransformerEncoderLayer off its eval fast path, as twin_cphoi does

    gen = torch.Generator().manual_seed(3000 + args.seed)
    clouds = [tp.ellipsoid_cloud(N, torch.tensor([0.25, 0.2, 0.15]) * (1 + b), gen) for b in range(B)]
    pos = torch.stack([p for p, _ in clouds])
    normals = torch.stack([n for _, n in clouds])
    starts1 = torch.randint(0, N, (B,))
    starts2 = torch.randint(0, tp.fps_count(N, cfg["pointnet"]["sa1_ratio"]), (B,))
    graph, weights = tp.build_graph(pos, cfg["pointnet"], starts1, starts2)
    prompts = tt.PROMPTS[:B]
    ids, text_pad = tt.tokenize(vocab, prompts, ct["max_len"])

    r = torch.linalg.matrix_exp(torch.tensor([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]) * -0.4)
    tfm = torch.eye(4).repeat(B, 1, 1)
    tfm[:, :3, :3] = r
    tfm[:, :3, 3] = torch.randn(B, 3)
    prefix = torch.randn(B, cfg["context_len"], cfg["n_feats"])
    z = torch.randn(B, cfg["pred_len"], cfg["n_feats"])

    with torch.no_grad():
        text = text_enc(ids, text_pad)
        obj_emb = tp.encode(obj, pos, normals, graph, weights)
        fn = lambda x, t: model.guided(x, prefix, torch.full((B,), t), tfm, obj_emb, pos, text, text_pad, scale)
        x0 = ddim(fn, z, cfg["diffusion_steps"])
    _, ac = cosine_schedule(cfg["diffusion_steps"])

    meta = {"guidance": str(scale), "torch": torch.__version__, "config": json.dumps(cfg), "vocab": json.dumps(vocab),
            "prompts": "\n".join(prompts)}
    tensors = {"input.z": z, "input.prefix": prefix, "input.tfm": tfm, "input.points": pos, "input.normals": normals,
               "graph.starts1": starts1, "graph.starts2": starts2, "output.x0": x0,
               "schedule.alpha_bar": torch.from_numpy(ac)}
    tensors.update({"param." + k: v for k, v in model.state_dict().items() if v.is_floating_point()})
    st_io.save(args.out, tensors, meta)


if __name__ == "__main__":
    main()
