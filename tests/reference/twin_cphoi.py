"""PyTorch twin of the CPHOI denoiser (spec 5), built from stock modules as the reference builds it:
nn.Linear input/output processes, MDM's sinusoidal PositionalEncoding and TimestepEmbedder,
nn.TransformerDecoder of post-norm nn.TransformerDecoderLayer (GELU), the memory
[time, root transform, object points, text] with type embeddings, and classifier-free guidance
with cond and uncond batched in one call (text features zeroed before embed_text).

The object encoder (PointNet++) and the compact text encoder come from their own twins; the
denoiser can also start from cached object features (obj_emb), as the reference's inference does.
"""
import json
import math

import torch
import torch.nn as nn

from twin_layers import mdm_positional_table, nerf


def root_transform_features(tfm):
    r, t = tfm[:, :3, :3], tfm[:, :3, 3]
    euler = torch.stack([torch.atan2(-r[:, 1, 2], r[:, 2, 2]), torch.asin(r[:, 0, 2].clamp(-1, 1)),
                         torch.atan2(-r[:, 0, 1], r[:, 0, 0])], -1)
    return torch.cat([nerf(t, 10), r[:, 0, :], r[:, 1, :], euler], -1)


class Box(nn.Module):
    """A named container, so that state_dict keys read like the reference's (input_process.poseEmbedding)."""


class CphoiTwin(nn.Module):
    def __init__(self, cfg, object_encoder=None, text_encoder=None):
        super().__init__()
        d, f = cfg["latent_dim"], cfg["n_feats"]
        self.cfg = cfg
        self.input_process = Box()
        self.input_process.poseEmbedding = nn.Linear(f, d)
        self.output_process = Box()
        self.output_process.poseFinal = nn.Linear(d, f)
        self.embed_timestep = Box()
        self.embed_timestep.time_embed = nn.Sequential(nn.Linear(d, d), nn.SiLU(), nn.Linear(d, d))
        layer = nn.TransformerDecoderLayer(d, cfg["heads"], cfg["ff"], dropout=cfg["dropout"], activation="gelu")
        self.seqTransDecoder = nn.TransformerDecoder(layer, num_layers=cfg["layers"])
        text_dim = cfg["compact_text"]["dim"] if cfg["text_encoder"] == "compact" else cfg["text_dim"]
        self.embed_text = nn.Linear(text_dim, d)
        nerf_dim = 3 * (2 * cfg["nerf_freqs"] + 1)
        self.embed_obj = nn.Linear(cfg["pointnet"]["out_dim"] + nerf_dim, d)
        self.init_tfm_encoder = Box()
        self.init_tfm_encoder.linear = nn.Linear(72, d)
        for name in ["time", "init_tfm", "points", "text"]:
            setattr(self, name + "_type_embedding", nn.Parameter(0.1 * torch.randn(d)))
        if object_encoder is not None:
            self.object_encoder = object_encoder
        if text_encoder is not None:
            self.text_encoder = text_encoder
        self.register_buffer("pe", mdm_positional_table(5000, d), persistent=False)

    def memory(self, tfm, obj_emb, pos, text, text_pad, text_null):
        """Memory tokens (S, B, d) and key padding mask (B, S) for B rows; text_null (B,) zeroes a row's text."""
        b, n = pos.shape[:2]
        tfm_tok = self.init_tfm_encoder.linear(root_transform_features(tfm)) + self.init_tfm_type_embedding
        pts = self.embed_obj(torch.cat([obj_emb, nerf(pos, self.cfg["nerf_freqs"])], -1)) + self.points_type_embedding
        text = text * (1.0 - text_null.to(text.dtype))[:, None, None]
        txt = self.embed_text(text) + self.text_type_embedding
        mem = torch.cat([tfm_tok[:, None], pts, txt], 1).transpose(0, 1)
        pad = torch.cat([torch.zeros(b, 1 + n, dtype=torch.bool), text_pad.bool()], 1)
        return mem, pad

    def forward(self, x_t, prefix, t, mem, pad):
        """x_t (B, P, F), prefix (B, C, F), t (B,) -> x0 (B, P, F)."""
        c = prefix.shape[1]
        x = torch.cat([prefix, x_t], 1)
        tok = self.input_process.poseEmbedding(x).transpose(0, 1) + self.pe[: x.shape[1], None, :]
        time = self.embed_timestep.time_embed(self.pe[t]) + self.time_type_embedding
        memory = torch.cat([time[None], mem], 0)
        mask = torch.cat([torch.zeros(pad.shape[0], 1, dtype=torch.bool), pad], 1)
        out = self.seqTransDecoder(tok, memory, memory_key_padding_mask=mask)
        return self.output_process.poseFinal(out[c:]).transpose(0, 1)

    def guided(self, x_t, prefix, t, tfm, obj_emb, pos, text, text_pad, scale):
        """Classifier-free guidance with cond and uncond batched in one call (as the reference runs it)."""
        b = x_t.shape[0]
        two = lambda v: torch.cat([v, v], 0)
        null = torch.cat([torch.zeros(b), torch.ones(b)])
        mem, pad = self.memory(two(tfm), two(obj_emb), two(pos), two(text), two(text_pad), null)
        out = self.forward(two(x_t), two(prefix), two(t), mem, pad)
        cond, uncond = out[:b], out[b:]
        return uncond + scale * (cond - uncond)


def config_from_metadata(meta):
    return json.loads(meta["config"])


# ---- parity fixture: a random model and condition, forward + backward through guidance ----------

def fixture_config(name):
    """The configs of the parity fixture, in CphoiConfig's JSON layout."""
    from twin_pointnet import CONFIGS
    pn = {k: v for k, v in CONFIGS[name].items() if k not in ("batch", "points")}
    cfg = dict(latent_dim=512, layers=8, heads=4, ff=1024, n_feats=721, context_len=15, pred_len=100, n_points=512,
               diffusion_steps=8, nerf_freqs=10, dropout=0.0, cond_mask_prob=0.1, pointnet=pn,
               text_encoder="external", text_dim=768,
               compact_text=dict(dim=256, layers=2, heads=4, ff=512, max_len=32, dropout=0.1, ln_eps=1e-5))
    if name == "small":
        cfg.update(latent_dim=32, layers=2, heads=4, ff=64, n_points=64, text_encoder="compact",
                   compact_text=dict(dim=16, layers=1, heads=2, ff=24, max_len=12, dropout=0.0, ln_eps=1e-5))
    return cfg


def main():
    import twin_common as tc
    import twin_pointnet as tp
    import twin_text as tt
    import st_io

    ap = tc.parser()
    ap.add_argument("--config", default="small", choices=["small", "paper"])
    args = ap.parse_args()
    tc.setup(args.seed)
    cfg = fixture_config(args.config)
    B, N, scale = 2, cfg["n_points"], 2.5
    meta = {"guidance": str(scale), "torch": torch.__version__}

    obj = tp.Encoder(cfg["pointnet"])
    text_enc, vocab = None, None
    if cfg["text_encoder"] == "compact":
        vocab = tt.build_vocab(tt.CORPUS, tt.MAX_SIZE)
        ct = cfg["compact_text"]
        text_enc = tt.CompactTextEncoder(len(vocab), ct["dim"], ct["layers"], ct["heads"], ct["ff"], ct["max_len"])
        meta["vocab"] = json.dumps(vocab)
    model = CphoiTwin(cfg, obj, text_enc)
    # Perturbations at the scale of the default init: 0.1 on 512-wide matrices (std ~0.025) would
    # make attention so peaked that torch float32 and float64 disagree by ~4e-3 on the gradients.
    tc.randomize(model, 0.1 if args.config == "small" else 0.02)
    model.eval()
    if text_enc is not None:
        text_enc.train()  # dropout is 0; train() keeps nn.TransformerEncoderLayer on autograd's path

    gen = torch.Generator().manual_seed(2000 + args.seed)
    clouds = [tp.ellipsoid_cloud(N, torch.tensor([0.25, 0.2, 0.15]) * (1 + b), gen) for b in range(B)]
    pos = torch.stack([p for p, _ in clouds])
    normals = torch.stack([n for _, n in clouds])
    starts1 = torch.randint(0, N, (B,))
    starts2 = torch.randint(0, tp.fps_count(N, cfg["pointnet"]["sa1_ratio"]), (B,))
    graph, weights = tp.build_graph(pos, cfg["pointnet"], starts1, starts2)

    if text_enc is not None:
        prompts = tt.PROMPTS[:B]
        ids, text_pad = tt.tokenize(vocab, prompts, cfg["compact_text"]["max_len"])
        meta["prompts"] = "\n".join(prompts)
        text = None
    else:
        length = 12
        text = torch.randn(B, length, cfg["text_dim"])
        text_pad = torch.zeros(B, length, dtype=torch.uint8)
        text_pad[1, length - 4:] = 1

    r = torch.linalg.matrix_exp(torch.tensor([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]) * 0.6)
    tfm = torch.eye(4).repeat(B, 1, 1)
    tfm[:, :3, :3] = r
    tfm[:, :3, 3] = torch.randn(B, 3)
    x_t = torch.randn(B, cfg["pred_len"], cfg["n_feats"])
    prefix = torch.randn(B, cfg["context_len"], cfg["n_feats"])
    # Training uses a timestep per sample (small config); sampling and DNO one for the batch (paper).
    t = torch.tensor([3, 6]) if args.config == "small" else torch.tensor([5, 5])
    if args.dtype == "float64":  # same values, computed in double: tells which float32 side is closer
        model.double()
        pos, normals, tfm, x_t, prefix = (v.double() for v in (pos, normals, tfm, x_t, prefix))
        text = text.double() if text_enc is None else text
        weights = tuple(w.double() for w in weights)  # the float32 sampling is kept: indices are data
    x_t.requires_grad_()

    if text_enc is not None:
        text = text_enc(ids, text_pad)
    obj_emb = tp.encode(obj, pos, normals, graph, weights)
    x0 = model.guided(x_t, prefix, t, tfm, obj_emb, pos, text, text_pad, scale)
    cot = torch.randn_like(x0)
    (cot * x0).sum().backward()

    meta["config"] = json.dumps(cfg)
    tensors = {"input.x_t": x_t.detach(), "input.prefix": prefix, "input.t": t, "input.tfm": tfm,
               "input.points": pos, "input.normals": normals, "graph.starts1": starts1, "graph.starts2": starts2,
               "output.x0": x0.detach(), "cotangent.x0": cot, "grad.input.x_t": x_t.grad}
    if text_enc is None:
        tensors.update({"input.text": text, "input.text_pad": text_pad})
    tensors.update(tc.params_and_grads(model))
    st_io.save(args.out, tensors, meta)


if __name__ == "__main__":
    main()
