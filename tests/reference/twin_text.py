"""PyTorch twin of the compact text encoder (core/nn/text_encoder.h) and its word tokenizer.

The tokenizer is re-implemented here from its specification; the encoder is built from nn.Embedding,
nn.LayerNorm and nn.TransformerEncoderLayer (post-norm, GELU) with the C++ state_dict names. It runs
in train() mode with dropout 0, so autograd's path is used rather than the inference fast path
(which returns zeros at padded positions).

Writes: metadata corpus / max_size / vocab / prompts ("\n"-joined), input.ids and input.pad (the
tokenizer's output), param.*, output.tokens, cotangent.tokens and grad.* (all parameters).
Usage: twin_text.py --out FILE [--seed S]
"""
import collections

import torch
import torch.nn as nn

import st_io
import twin_common as tc

SPECIALS = ["[PAD]", "[UNK]", "[CLS]", "[SEP]"]
DIM, LAYERS, HEADS, FF, MAX_LEN, MAX_SIZE = 32, 2, 4, 48, 12, 40

# Words seen once at the end of the frequency order are cut by MAX_SIZE, so they become unknown.
CORPUS = [
    "A person picks up the mug and drinks from it.",
    "The person lifts the box with both hands, then puts it down.",
    "A person picks up the bottle and pours it into the mug.",
    "Someone passes the apple from the left hand to the right hand.",
    "The person inspects the camera; then hands it over!",
    "A person drinks from the café's cup (slowly).",
    "Person lifts the toothpaste, opens it and squeezes it.",
]
PROMPTS = [
    "A PERSON picks up the Mug, then drinks from it!",
    "Walk.",
    "The person lifts the café's box with both hands, then puts it down slowly; don't drop it.",
    "The person zzyzx the box",
    "  hands\tover   ",
]

_WORD = set(b"abcdefghijklmnopqrstuvwxyz0123456789'")
_SPACE = set(b" \t\n\v\f\r")


def split(text):
    """Lowercased pieces: runs of [a-z0-9'] and non-ASCII bytes, or single other non-space bytes."""
    b = bytes(c + 32 if 65 <= c <= 90 else c for c in text.encode("utf-8"))
    is_word = lambda c: c in _WORD or c >= 0x80
    out, i = [], 0
    while i < len(b):
        if b[i] in _SPACE:
            i += 1
            continue
        j = i + 1
        if is_word(b[i]):
            while j < len(b) and is_word(b[j]):
                j += 1
        out.append(b[i:j])
        i = j
    return out


def build_vocab(texts, max_size):
    counts = collections.Counter(p for t in texts for p in split(t))
    ordered = sorted(counts.items(), key=lambda kv: (-kv[1], kv[0]))  # ties in byte order
    return SPECIALS + [p.decode("utf-8") for p, _ in ordered[:max_size - len(SPECIALS)]]


def encode(vocab, text, max_len):
    ids = {t.encode("utf-8"): i for i, t in enumerate(vocab)}
    pieces = [ids.get(p, vocab.index("[UNK]")) for p in split(text)][:max_len - 2]
    return [vocab.index("[CLS]")] + pieces + [vocab.index("[SEP]")]


def tokenize(vocab, prompts, max_len):
    seqs = [encode(vocab, p, max_len) for p in prompts]
    length = max(len(s) for s in seqs)
    ids = torch.full((len(seqs), length), vocab.index("[PAD]"), dtype=torch.int64)
    pad = torch.ones(len(seqs), length, dtype=torch.uint8)
    for b, s in enumerate(seqs):
        ids[b, :len(s)] = torch.tensor(s)
        pad[b, :len(s)] = 0
    return ids, pad


class Embeddings(nn.Module):
    def __init__(self, vocab_size, dim=DIM, max_len=MAX_LEN):
        super().__init__()
        self.word_embeddings = nn.Embedding(vocab_size, dim)
        self.position_embeddings = nn.Embedding(max_len, dim)
        self.LayerNorm = nn.LayerNorm(dim)

    def forward(self, ids):
        pos = torch.arange(ids.shape[1])
        return self.LayerNorm(self.word_embeddings(ids) + self.position_embeddings(pos)[None])


class CompactTextEncoder(nn.Module):
    def __init__(self, vocab_size, dim=DIM, layers=LAYERS, heads=HEADS, ff=FF, max_len=MAX_LEN):
        super().__init__()
        self.embeddings = Embeddings(vocab_size, dim, max_len)
        self.layers = nn.ModuleList([
            nn.TransformerEncoderLayer(dim, heads, ff, dropout=0.0, activation="gelu", norm_first=False,
                                       batch_first=True) for _ in range(layers)])

    def forward(self, ids, pad):
        x = self.embeddings(ids)
        for layer in self.layers:
            x = layer(x, src_key_padding_mask=pad.bool())
        return x


def main():
    args = tc.parser().parse_args()
    tc.setup(args.seed)
    vocab = build_vocab(CORPUS, MAX_SIZE)
    ids, pad = tokenize(vocab, PROMPTS, MAX_LEN)
    m = CompactTextEncoder(len(vocab))
    tc.randomize(m)
    m.train()
    y = m(ids, pad)
    # The cotangent is random at every position, padded ones included: both sides compute padded
    # queries the same way (they attend to the valid keys), so this checks the most paths.
    cot = torch.randn_like(y)
    (cot * y).sum().backward()
    tensors = {"input.ids": ids, "input.pad": pad, "output.tokens": y, "cotangent.tokens": cot}
    tensors.update(tc.params_and_grads(m))
    st_io.save(args.out, tensors, {"corpus": "\n".join(CORPUS), "max_size": MAX_SIZE, "vocab": "\n".join(vocab),
                                   "prompts": "\n".join(PROMPTS), "torch": torch.__version__})


if __name__ == "__main__":
    main()
