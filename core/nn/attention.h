// Multi-head attention as in PyTorch nn.MultiheadAttention (batch_first = False semantics are a
// matter of the caller's row order; here rows are [batch, time]): packed in_proj [Q; K; V] weights,
// scaled dot product, key padding masks, dropout on the attention weights, output projection.
//
// Keys and values come as segments, each a run of rows per batch element with its own stride and
// padding mask. Softmax runs over all segments together, so attending to [time token, cached
// constant memory] equals attending to their concatenation without copying the cache per call.
#pragma once

#include <cstdint>
#include <span>

#include "nn/arena.h"
#include "nn/linear.h"
#include "nn/param_store.h"
#include "nn/run_mode.h"
#include "nn/tensor.h"

namespace hoidini::nn {

template <class T>
struct MhaW {
  View<T> in_proj_weight;  // [3d, d]: rows [Wq; Wk; Wv]
  View<T> in_proj_bias;    // [3d]
  LinearW<T> out_proj;     // [d, d]
  int64_t heads = 1;
  int64_t dim() const { return out_proj.out(); }
  LinearW<T> q() const { return rows(0, 1); }
  LinearW<T> kv() const { return rows(1, 2); }  // K and V projections together: [2d, d]
  LinearW<T> qkv() const { return rows(0, 3); }

 private:
  LinearW<T> rows(int64_t first, int64_t count) const {
    const int64_t d = dim();
    return {View<T>(in_proj_weight.data + first * d * d, Shape{count * d, d}),
            View<T>(in_proj_bias.data + first * d, Shape{count * d})};
  }
};

template <class T>
MhaW<T> bind_mha(const Binder<T>& b, int64_t dim, int64_t heads);

// Rows of keys and values: element (b, j, c) sits at k[b * batch_stride + j * ld + c].
template <class T>
struct KVSegment {
  const T* k = nullptr;
  const T* v = nullptr;
  int64_t len = 0, ld = 0, batch_stride = 0;
  const uint8_t* pad = nullptr;  // [B, len], nonzero = padding (ignored); null = all valid
};
// Gradients of a segment, same layout; null pointers skip them.
template <class T>
struct KVSegmentGrad {
  T* dk = nullptr;
  T* dv = nullptr;
};

// What attention saves for backward. probs are the softmax weights [B, H, Tq, Nk]; with dropout
// in training, keep [B, H, Tq, Nk] and probs_drop (the weights actually applied) are filled too.
template <class T>
struct AttentionTape {
  View<T> q_or_qkv;  // self: qkv [B*Tq, 3d]; cross: q [B*Tq, d]
  View<T> probs;
  View<uint8_t> keep;
  View<T> probs_drop;
  View<T> ctx;                   // [B*Tq, d], heads concatenated, before out_proj
  bool dropout_applied = false;  // set by the forward pass
  static AttentionTape alloc(Arena& a, int64_t B, int64_t tq, int64_t nk, int64_t d, int64_t heads, bool self,
                             bool dropout);
};

struct AttentionDims {
  int64_t batch = 1, tq = 1, heads = 1;
  double dropout = 0.0;
};

// Self-attention over x [B*T, d]; key_pad [B, T] may be null.
template <class T>
void self_attention_forward(View<T> y, CView<T> x, const uint8_t* key_pad, const MhaW<T>& w,
                            const AttentionDims& dims, const RunMode& mode, AttentionTape<T>& tape);
// dx is written, or added to when accumulate_dx (the residual path already holds its gradient).
template <class T>
void self_attention_backward(View<T> dx, const MhaW<T>* dw, CView<T> dy, CView<T> x, const uint8_t* key_pad,
                             const MhaW<T>& w, const AttentionDims& dims, const AttentionTape<T>& tape,
                             Arena& scratch, bool accumulate_dx = false);

// Cross-attention of x [B*T, d] over memory segments whose K/V are already projected.
template <class T>
void cross_attention_forward(View<T> y, CView<T> x, std::span<const KVSegment<T>> mem, const MhaW<T>& w,
                             const AttentionDims& dims, const RunMode& mode, AttentionTape<T>& tape);
// dmem may be empty (memory constant: only dx) or hold one entry per segment (null entries skip).
template <class T>
void cross_attention_backward(View<T> dx, const MhaW<T>* dw, std::span<const KVSegmentGrad<T>> dmem,
                              CView<T> dy, CView<T> x, std::span<const KVSegment<T>> mem, const MhaW<T>& w,
                              const AttentionDims& dims, const AttentionTape<T>& tape, Arena& scratch,
                              bool accumulate_dx = false);

// The [K | V] projection of memory tokens m [N, d] -> kv [N, 2d] (a segment with ld = 2d).
template <class T>
void project_kv_forward(View<T> kv, CView<T> m, const MhaW<T>& w);
template <class T>
void project_kv_backward(View<T> dm, const MhaW<T>* dw, CView<T> dkv, CView<T> m, const MhaW<T>& w,
                         bool accumulate_dm = false);

}  // namespace hoidini::nn
