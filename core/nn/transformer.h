// Post-norm transformer layers, exactly PyTorch's nn.TransformerDecoderLayer / nn.TransformerEncoderLayer
// with norm_first=False and activation="gelu":
//   decoder: x = LN1(x + Drop(SelfAttn(x))); x = LN2(x + Drop(CrossAttn(x, mem))); x = LN3(x + Drop(FF(x)))
//   encoder: x = LN1(x + Drop(SelfAttn(x))); x = LN2(x + Drop(FF(x)))
//   FF(x) = W2 Drop(GELU(W1 x)).
// Both are built from the same three sub-blocks (attention, add & norm, feed-forward).
#pragma once

#include <span>
#include <vector>

#include "nn/arena.h"
#include "nn/attention.h"
#include "nn/layer_norm.h"
#include "nn/linear.h"

namespace hoidini::nn {

struct TransformerDims {
  int64_t dim = 0, heads = 1, ff = 0;
  double dropout = 0.0;
  double ln_eps = 1e-5;
};

template <class T>
struct DecoderLayerW {
  MhaW<T> self_attn, multihead_attn;
  LinearW<T> linear1, linear2;
  LayerNormW<T> norm1, norm2, norm3;
};
template <class T>
struct EncoderLayerW {
  MhaW<T> self_attn;
  LinearW<T> linear1, linear2;
  LayerNormW<T> norm1, norm2;
};

template <class T>
DecoderLayerW<T> bind_decoder_layer(const Binder<T>& b, const TransformerDims& d);
template <class T>
EncoderLayerW<T> bind_encoder_layer(const Binder<T>& b, const TransformerDims& d);

// out = LN(x + Drop(branch)), saved for backward.
template <class T>
struct AddNormTape {
  View<T> sum, mean, rstd, out;
  View<uint8_t> keep;
  bool dropout_applied = false;
};
// FF(x) = W2 Drop(GELU(W1 x)).
template <class T>
struct FeedForwardTape {
  View<T> pre;  // W1 x + b1            [M, ff]
  View<T> act;  // Drop(GELU(pre))      [M, ff]
  View<uint8_t> keep;
  bool dropout_applied = false;
};

template <class T>
struct DecoderLayerTape {
  AttentionTape<T> self_attn, cross_attn;
  AddNormTape<T> norm1, norm2, norm3;
  FeedForwardTape<T> ff;
  View<T> branch;  // scratch for each branch output before its add & norm
  const View<T>& out() const { return norm3.out; }
  static DecoderLayerTape alloc(Arena& a, int64_t batch, int64_t tq, int64_t n_mem, const TransformerDims& d,
                                bool training);
};
template <class T>
struct EncoderLayerTape {
  AttentionTape<T> self_attn;
  AddNormTape<T> norm1, norm2;
  FeedForwardTape<T> ff;
  View<T> branch;
  const View<T>& out() const { return norm2.out; }
  static EncoderLayerTape alloc(Arena& a, int64_t batch, int64_t tq, const TransformerDims& d, bool training);
};

// x [B*T, d] -> tape.out(). mem: the cross-attention key/value segments (already projected).
template <class T>
void decoder_layer_forward(CView<T> x, std::span<const KVSegment<T>> mem, const DecoderLayerW<T>& w,
                           const TransformerDims& d, int64_t batch, const RunMode& mode,
                           DecoderLayerTape<T>& tape);
// dx written; dw (nullable) accumulated; dmem empty = memory constant, else one entry per segment.
template <class T>
void decoder_layer_backward(View<T> dx, const DecoderLayerW<T>* dw, std::span<const KVSegmentGrad<T>> dmem,
                            CView<T> dout, CView<T> x, std::span<const KVSegment<T>> mem,
                            const DecoderLayerW<T>& w, const TransformerDims& d, int64_t batch,
                            const DecoderLayerTape<T>& tape, Arena& scratch);

// key_pad [B, T] (nullable) masks padded tokens as keys.
template <class T>
void encoder_layer_forward(CView<T> x, const uint8_t* key_pad, const EncoderLayerW<T>& w,
                           const TransformerDims& d, int64_t batch, const RunMode& mode,
                           EncoderLayerTape<T>& tape);
template <class T>
void encoder_layer_backward(View<T> dx, const EncoderLayerW<T>* dw, CView<T> dout, CView<T> x,
                            const uint8_t* key_pad, const EncoderLayerW<T>& w, const TransformerDims& d,
                            int64_t batch, const EncoderLayerTape<T>& tape, Arena& scratch);

}  // namespace hoidini::nn
