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
        self.register_buffer("pe", mdm_positional_table(cfg["pe_max_len"], d), persistent=False)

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
