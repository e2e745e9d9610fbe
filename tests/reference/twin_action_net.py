"""PyTorch twin of the action classifier's network (core/nn/action_net.h), from PyTorch's own layers.

Two sequences of 13 and 10 frames (spans of the 4 segments uneven), the mean cross-entropy of their
logits as the loss. Writes param.*, input.x0, input.x1, input.labels, output.logits,
output.embedding and grad.* (the parameters' gradients of the loss) to one safetensors file.
Usage: twin_action_net.py --out FILE [--seed S]
"""
import torch
import torch.nn as nn

import st_io
import twin_common as tc

IN, HIDDEN, EMBED, CLASSES, SEGMENTS = 19, 16, 12, 5, 4


class ActionNet(nn.Module):
    def __init__(self):
        super().__init__()
        self.frame1 = nn.Linear(IN, HIDDEN)
        self.frame2 = nn.Linear(HIDDEN, HIDDEN)
        self.embed = nn.Linear(SEGMENTS * HIDDEN, EMBED)
        self.head = nn.Linear(EMBED, CLASSES)
        self.act = nn.GELU()

    def forward(self, x):
        h = self.act(self.frame2(self.act(self.frame1(x))))
        f = x.shape[0]
        seg = torch.arange(f) * SEGMENTS // f  # frame f is in span f * S / F
        pooled = torch.cat([h[seg == s].mean(0) for s in range(SEGMENTS)])
        e = self.act(self.embed(pooled))
        return self.head(e), e


def main():
    args = tc.parser().parse_args()
    tc.setup(args.seed)
    m = ActionNet()
    tc.randomize(m)
    xs = [torch.randn(13, IN), torch.randn(10, IN)]
    labels = torch.tensor([3, 1])
    outs = [m(x) for x in xs]
    logits = torch.stack([o[0] for o in outs])
    emb = torch.stack([o[1] for o in outs])
    nn.functional.cross_entropy(logits, labels).backward()
    tensors = {"input.x0": xs[0], "input.x1": xs[1], "input.labels": labels, "output.logits": logits.detach(),
               "output.embedding": emb.detach()}
    tensors.update(tc.params_and_grads(m))
    st_io.save(args.out, tensors, {"torch": torch.__version__})


if __name__ == "__main__":
    main()
