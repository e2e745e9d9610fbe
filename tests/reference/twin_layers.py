"""PyTorch twins of the single layers of core/nn, built from PyTorch's own modules.

Each case draws random parameters and inputs, runs forward and backward with a random cotangent,
and writes param.*, input.*, output.*, grad.* (and cotangent.*) to one safetensors file that the
C++ parity test loads. Usage: twin_layers.py --case NAME --out FILE [--seed S]
"""
import math

import torch
import torch.nn as nn

import st_io
import twin_common as tc


def backward(outputs, inputs, module=None):
    """Random cotangent per output; returns cotangents and input gradients."""
    cots = {k: torch.randn_like(v) for k, v in outputs.items()}
    loss = sum((cots[k] * v).sum() for k, v in outputs.items())
    loss.backward()
    grads = {"grad.input." + k: (v.grad if v.grad is not None else torch.zeros_like(v)) for k, v in inputs.items()
             if v.is_floating_point() and v.requires_grad}
    return {"cotangent." + k: v for k, v in cots.items()}, grads


def case_linear():
    m = nn.Linear(37, 23)
    tc.randomize(m)
    x = torch.randn(2, 5, 37, requires_grad=True)
    return m, {"x": x}, {"y": m(x)}, {}


def case_layer_norm():
    m = nn.LayerNorm(48)
    tc.randomize(m)
    x = (3.0 * torch.randn(10, 48) + 1.5).requires_grad_()
    return m, {"x": x}, {"y": m(x)}, {}


def case_activations():
    x = (3.0 * torch.randn(3000)).requires_grad_()
    return None, {"x": x}, {"gelu": nn.functional.gelu(x), "silu": nn.functional.silu(x),
                            "relu": nn.functional.relu(x)}, {}


def case_batch_norm_train():
    m = nn.BatchNorm1d(16)
    tc.randomize(m)
    m.train()
    before = {"param." + k: v.clone() for k, v in m.state_dict().items() if v.is_floating_point()}
    x = (2.0 * torch.randn(40, 16) + 0.5).requires_grad_()
    y = m(x)
    # The updated running statistics are outputs too (they must match torch's unbiased update).
    return m, {"x": x}, {"y": y}, {"after.running_mean": m.running_mean.clone(),
                                   "after.running_var": m.running_var.clone(), **before}


def case_batch_norm_eval():
    m = nn.BatchNorm1d(16)
    tc.randomize(m)
    m.eval()
    x = (2.0 * torch.randn(40, 16) + 0.5).requires_grad_()
    return m, {"x": x}, {"y": m(x)}, {}


def case_embedding():
    m = nn.Embedding(50, 16)
    tc.randomize(m)
    ids = torch.randint(0, 50, (3, 7))
    return m, {"ids": ids}, {"y": m(ids)}, {}


def padding_mask(batch, length):
    """Key padding mask with a different number of padded positions per batch element (never all)."""
    mask = torch.zeros(batch, length, dtype=torch.bool)
    for b in range(batch):
        mask[b, length - b:] = True if b > 0 else False
    return mask


def case_self_attention():
    d, h, t, b = 32, 4, 7, 3
    m = nn.MultiheadAttention(d, h, dropout=0.0)
    tc.randomize(m)
    x = torch.randn(b, t, d, requires_grad=True)
    mask = padding_mask(b, t)
    xt = x.transpose(0, 1)
    y, _ = m(xt, xt, xt, key_padding_mask=mask, need_weights=False)
    return m, {"x": x, "key_pad": mask.to(torch.uint8)}, {"y": y.transpose(0, 1)}, {"config.heads": torch.tensor(h)}


def case_cross_attention():
    d, h, tq, nk, b = 32, 4, 6, 9, 3
    m = nn.MultiheadAttention(d, h, dropout=0.0)
    tc.randomize(m)
    x = torch.randn(b, tq, d, requires_grad=True)
    mem = torch.randn(b, nk, d, requires_grad=True)
    mask = padding_mask(b, nk)
    y, _ = m(x.transpose(0, 1), mem.transpose(0, 1), mem.transpose(0, 1), key_padding_mask=mask, need_weights=False)
    return m, {"x": x, "mem": mem, "key_pad": mask.to(torch.uint8)}, {"y": y.transpose(0, 1)}, {
        "config.heads": torch.tensor(h)}


def case_decoder_layer():
    d, h, ff, tq, nk, b = 32, 4, 48, 7, 10, 2
    m = nn.TransformerDecoderLayer(d, h, ff, dropout=0.0, activation="gelu", norm_first=False)
    tc.randomize(m)
    x = torch.randn(b, tq, d, requires_grad=True)
    mem = torch.randn(b, nk, d, requires_grad=True)
    mask = padding_mask(b, nk)
    y = m(x.transpose(0, 1), mem.transpose(0, 1), memory_key_padding_mask=mask)
    return m, {"x": x, "mem": mem, "key_pad": mask.to(torch.uint8)}, {"y": y.transpose(0, 1)}, {
        "config.heads": torch.tensor(h)}


def case_encoder_layer():
    d, h, ff, t, b = 32, 4, 48, 8, 3
    m = nn.TransformerEncoderLayer(d, h, ff, dropout=0.0, activation="gelu", norm_first=False)
    tc.randomize(m)
    m.train()  # autograd path, not the inference fast path
    x = torch.randn(b, t, d, requires_grad=True)
    mask = padding_mask(b, t)
    y = m(x.transpose(0, 1), src_key_padding_mask=mask)
    return m, {"x": x, "key_pad": mask.to(torch.uint8)}, {"y": y.transpose(0, 1)}, {"config.heads": torch.tensor(h)}


def mdm_positional_table(max_len, d):
    """MDM's PositionalEncoding buffer, as the reference builds it (float32)."""
    pe = torch.zeros(max_len, d)
    position = torch.arange(0, max_len, dtype=torch.float).unsqueeze(1)
    div_term = torch.exp(torch.arange(0, d, 2).float() * (-math.log(10000.0) / d))
    pe[:, 0::2] = torch.sin(position * div_term)
    pe[:, 1::2] = torch.cos(position * div_term)
    return pe


def case_timestep_embedder():
    d = 32
    m = nn.Module()
    m.time_embed = nn.Sequential(nn.Linear(d, d), nn.SiLU(), nn.Linear(d, d))
    tc.randomize(m)
    pe = mdm_positional_table(5000, d)
    t = torch.tensor([0, 3, 7, 5])
    y = m.time_embed(pe[t])
    return m, {"t": t}, {"y": y}, {"pe_table": pe[:200]}


def nerf(x, freqs):
    parts = [x]
    for k in range(freqs):
        f = (2.0 ** k) * math.pi
        parts += [torch.sin(f * x), torch.cos(f * x)]
    return torch.cat(parts, dim=-1)


def case_nerf():
    x = (0.3 * torch.randn(20, 3)).requires_grad_()
    return None, {"x": x}, {"y": nerf(x, 10)}, {}


def axis_angle_to_matrix(aa):
    theta = aa.norm(dim=-1, keepdim=True)
    k = aa / theta
    kx, ky, kz = k.unbind(-1)
    zero = torch.zeros_like(kx)
    kmat = torch.stack([zero, -kz, ky, kz, zero, -kx, -ky, kx, zero], -1).reshape(*aa.shape[:-1], 3, 3)
    eye = torch.eye(3).expand_as(kmat)
    s, c = torch.sin(theta)[..., None], torch.cos(theta)[..., None]
    return eye + s * kmat + (1 - c) * kmat @ kmat


def case_root_transform():
    b = 5
    r = axis_angle_to_matrix(torch.randn(b, 3))
    tfm = torch.zeros(b, 4, 4)
    tfm[:, :3, :3] = r
    tfm[:, :3, 3] = torch.randn(b, 3)
    tfm[:, 3, 3] = 1
    euler = torch.stack([torch.atan2(-r[:, 1, 2], r[:, 2, 2]), torch.asin(r[:, 0, 2]),
                         torch.atan2(-r[:, 0, 1], r[:, 0, 0])], -1)
    y = torch.cat([nerf(tfm[:, :3, 3], 10), r[:, 0, :], r[:, 1, :], euler], -1)
    return None, {"tfm": tfm}, {"y": y}, {}


def main():
    ap = tc.parser()
    ap.add_argument("--case", required=True)
    args = ap.parse_args()
    tc.setup(args.seed)
    module, inputs, outputs, extra = globals()["case_" + args.case]()
    tensors = {"input." + k: v for k, v in inputs.items()}
    tensors.update({"output." + k: v for k, v in outputs.items()})
    if any(v.requires_grad for v in outputs.values()):
        cots, grads = backward(outputs, inputs, module)
        tensors.update(cots)
        tensors.update(grads)
    if module is not None:
        tensors.update(tc.params_and_grads(module))
    tensors.update(extra)
    st_io.save(args.out, tensors, {"case": args.case, "torch": torch.__version__})


if __name__ == "__main__":
    main()
