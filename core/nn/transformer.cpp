#include "nn/transformer.h"

#include "nn/activations.h"
#include "nn/dropout.h"

namespace hoidini::nn {

namespace {

// Dropout sites inside one layer (mixed into the layer's dropout key).
enum Site : uint64_t { kSelfAttn = 1, kCrossAttn, kDrop1, kDrop2, kDrop3, kDropFF };

template <class T>
AddNormTape<T> alloc_add_norm(Arena& a, int64_t m, int64_t d, bool training) {
  AddNormTape<T> t{a.alloc<T>({m, d}), a.alloc<T>({m}), a.alloc<T>({m}), a.alloc<T>({m, d}), {}, false};
  if (training) t.keep = a.alloc<uint8_t>({m, d});
  return t;
}

template <class T>
FeedForwardTape<T> alloc_ff(Arena& a, int64_t m, int64_t ff, bool training) {
  FeedForwardTape<T> t{a.alloc<T>({m, ff}), a.alloc<T>({m, ff}), {}, false};
  if (training) t.keep = a.alloc<uint8_t>({m, ff});
  return t;
}

// out = LN(x + Drop(branch)); branch may be overwritten.
template <class T>
void add_norm_forward(CView<T> x, View<T> branch, const LayerNormW<T>& ln, double p, const RunMode& mode,
                      uint64_t site, AddNormTape<T>& t) {
  t.dropout_applied = mode.training && p > 0.0;
  if (t.dropout_applied) dropout_forward<T>(branch, t.keep, branch, p, mode.key(site));
  const int64_t n = x.numel();
#pragma omp parallel for schedule(static) if (n > 65536)
  for (int64_t i = 0; i < n; ++i) t.sum.data[i] = x.data[i] + branch.data[i];
  layer_norm_forward<T>(t.out, t.mean, t.rstd, t.sum, ln);
}

// From the output gradient: ds = dLN(dout) is the gradient of the residual input; the branch's
// gradient is ds through the dropout mask (written into dbranch, or ds itself without dropout).
// Every branch backward reads its output gradient completely before it adds into the residual
// gradient, so dbranch may alias ds.
template <class T>
View<T> add_norm_backward(View<T> ds, const LayerNormW<T>* dln, CView<T> dout, const LayerNormW<T>& ln,
                          double p, const AddNormTape<T>& t, Arena& scratch) {
  layer_norm_backward<T>(ds, dln, dout, t.sum, t.mean, t.rstd, ln);
  if (!t.dropout_applied) return ds;
  View<T> dbranch = scratch.alloc<T>(ds.shape);
  dropout_backward<T>(dbranch, ds, t.keep, p);
  return dbranch;
}

template <class T>
void feed_forward_forward(View<T> out, CView<T> x, const LinearW<T>& l1, const LinearW<T>& l2, double p,
                          const RunMode& mode, FeedForwardTape<T>& t) {
  linear_forward<T>(t.pre, x, l1);
  gelu_forward<T>(t.act, t.pre);
  t.dropout_applied = mode.training && p > 0.0;
  if (t.dropout_applied) dropout_forward<T>(t.act, t.keep, t.act, p, mode.key(kDropFF));
  linear_forward<T>(out, t.act, l2);
}

// dx += FF'(x)^T dout (the residual gradient is already in dx).
template <class T>
void feed_forward_backward(View<T> dx, const LinearW<T>* dl1, const LinearW<T>* dl2, CView<T> dout,
                           CView<T> x, const LinearW<T>& l1, const LinearW<T>& l2, double p,
                           const FeedForwardTape<T>& t, Arena& scratch) {
  ArenaScope scope(scratch);
  View<T> dact = scratch.alloc<T>(t.act.shape);
  linear_backward<T>(dact, dl2, dout, t.act, l2);
  if (t.dropout_applied) dropout_backward<T>(dact, dact, t.keep, p);
  gelu_backward<T>(dact, dact, t.pre);
  linear_backward<T>(dx, dl1, dact, x, l1, /*accumulate_dx=*/true);
}

}  // namespace

template <class T>
DecoderLayerW<T> bind_decoder_layer(const Binder<T>& b, const TransformerDims& d) {
  return {
      bind_mha(b.scope("self_attn"), d.dim, d.heads),     bind_mha(b.scope("multihead_attn"), d.dim, d.heads),
      bind_linear(b.scope("linear1"), d.dim, d.ff),       bind_linear(b.scope("linear2"), d.ff, d.dim),
      bind_layer_norm(b.scope("norm1"), d.dim, d.ln_eps), bind_layer_norm(b.scope("norm2"), d.dim, d.ln_eps),
      bind_layer_norm(b.scope("norm3"), d.dim, d.ln_eps)};
}

template <class T>
EncoderLayerW<T> bind_encoder_layer(const Binder<T>& b, const TransformerDims& d) {
  return {bind_mha(b.scope("self_attn"), d.dim, d.heads), bind_linear(b.scope("linear1"), d.dim, d.ff),
          bind_linear(b.scope("linear2"), d.ff, d.dim), bind_layer_norm(b.scope("norm1"), d.dim, d.ln_eps),
          bind_layer_norm(b.scope("norm2"), d.dim, d.ln_eps)};
}

template <class T>
DecoderLayerTape<T> DecoderLayerTape<T>::alloc(Arena& a, int64_t batch, int64_t tq, int64_t n_mem,
                                               const TransformerDims& d, bool training) {
  const int64_t m = batch * tq;
  const bool drop = training && d.dropout > 0.0;
  DecoderLayerTape t;
  t.self_attn = AttentionTape<T>::alloc(a, batch, tq, tq, d.dim, d.heads, true, drop);
  t.cross_attn = AttentionTape<T>::alloc(a, batch, tq, n_mem, d.dim, d.heads, false, drop);
  t.norm1 = alloc_add_norm<T>(a, m, d.dim, drop);
  t.norm2 = alloc_add_norm<T>(a, m, d.dim, drop);
  t.norm3 = alloc_add_norm<T>(a, m, d.dim, drop);
  t.ff = alloc_ff<T>(a, m, d.ff, drop);
  t.branch = a.alloc<T>({m, d.dim});
  return t;
}

template <class T>
EncoderLayerTape<T> EncoderLayerTape<T>::alloc(Arena& a, int64_t batch, int64_t tq, const TransformerDims& d,
                                               bool training) {
  const int64_t m = batch * tq;
  const bool drop = training && d.dropout > 0.0;
  EncoderLayerTape t;
  t.self_attn = AttentionTape<T>::alloc(a, batch, tq, tq, d.dim, d.heads, true, drop);
  t.norm1 = alloc_add_norm<T>(a, m, d.dim, drop);
  t.norm2 = alloc_add_norm<T>(a, m, d.dim, drop);
  t.ff = alloc_ff<T>(a, m, d.ff, drop);
  t.branch = a.alloc<T>({m, d.dim});
  return t;
}

template <class T>
void decoder_layer_forward(CView<T> x, std::span<const KVSegment<T>> mem, const DecoderLayerW<T>& w,
                           const TransformerDims& d, int64_t batch, const RunMode& mode,
                           DecoderLayerTape<T>& t) {
  const AttentionDims ad{batch, x.rows() / batch, d.heads, d.dropout};
  self_attention_forward<T>(t.branch, x, nullptr, w.self_attn, ad, mode.sub(kSelfAttn), t.self_attn);
  add_norm_forward<T>(x, t.branch, w.norm1, d.dropout, mode, kDrop1, t.norm1);
  cross_attention_forward<T>(t.branch, t.norm1.out, mem, w.multihead_attn, ad, mode.sub(kCrossAttn),
                             t.cross_attn);
  add_norm_forward<T>(t.norm1.out, t.branch, w.norm2, d.dropout, mode, kDrop2, t.norm2);
  feed_forward_forward<T>(t.branch, t.norm2.out, w.linear1, w.linear2, d.dropout, mode, t.ff);
  add_norm_forward<T>(t.norm2.out, t.branch, w.norm3, d.dropout, mode, kDrop3, t.norm3);
}

template <class T>
void decoder_layer_backward(View<T> dx, const DecoderLayerW<T>* dw, std::span<const KVSegmentGrad<T>> dmem,
                            CView<T> dout, CView<T> x, std::span<const KVSegment<T>> mem,
                            const DecoderLayerW<T>& w, const TransformerDims& d, int64_t batch,
                            const DecoderLayerTape<T>& t, Arena& scratch) {
  ArenaScope scope(scratch);
  const AttentionDims ad{batch, x.rows() / batch, d.heads, d.dropout};
  View<T> ds = scratch.alloc<T>(x.shape);
  // Feed-forward block: ds (residual into norm2.out) += FF'^T dbranch.
  View<T> dbranch =
      add_norm_backward<T>(ds, dw ? &dw->norm3 : nullptr, dout, w.norm3, d.dropout, t.norm3, scratch);
  feed_forward_backward<T>(ds, dw ? &dw->linear1 : nullptr, dw ? &dw->linear2 : nullptr, dbranch, t.norm2.out,
                           w.linear1, w.linear2, d.dropout, t.ff, scratch);
  // Cross-attention block.
  View<T> ds2 = scratch.alloc<T>(x.shape);
  dbranch = add_norm_backward<T>(ds2, dw ? &dw->norm2 : nullptr, ds, w.norm2, d.dropout, t.norm2, scratch);
  cross_attention_backward<T>(ds2, dw ? &dw->multihead_attn : nullptr, dmem, dbranch, t.norm1.out, mem,
                              w.multihead_attn, ad, t.cross_attn, scratch, /*accumulate_dx=*/true);
  // Self-attention block, into dx.
  dbranch = add_norm_backward<T>(dx, dw ? &dw->norm1 : nullptr, ds2, w.norm1, d.dropout, t.norm1, scratch);
  self_attention_backward<T>(dx, dw ? &dw->self_attn : nullptr, dbranch, x, nullptr, w.self_attn, ad,
                             t.self_attn, scratch, /*accumulate_dx=*/true);
}

template <class T>
void encoder_layer_forward(CView<T> x, const uint8_t* key_pad, const EncoderLayerW<T>& w,
                           const TransformerDims& d, int64_t batch, const RunMode& mode,
                           EncoderLayerTape<T>& t) {
  const AttentionDims ad{batch, x.rows() / batch, d.heads, d.dropout};
  self_attention_forward<T>(t.branch, x, key_pad, w.self_attn, ad, mode.sub(kSelfAttn), t.self_attn);
  add_norm_forward<T>(x, t.branch, w.norm1, d.dropout, mode, kDrop1, t.norm1);
  feed_forward_forward<T>(t.branch, t.norm1.out, w.linear1, w.linear2, d.dropout, mode, t.ff);
  add_norm_forward<T>(t.norm1.out, t.branch, w.norm2, d.dropout, mode, kDrop2, t.norm2);
}

template <class T>
void encoder_layer_backward(View<T> dx, const EncoderLayerW<T>* dw, CView<T> dout, CView<T> x,
                            const uint8_t* key_pad, const EncoderLayerW<T>& w, const TransformerDims& d,
                            int64_t batch, const EncoderLayerTape<T>& t, Arena& scratch) {
  ArenaScope scope(scratch);
  const AttentionDims ad{batch, x.rows() / batch, d.heads, d.dropout};
  View<T> ds = scratch.alloc<T>(x.shape);
  View<T> dbranch =
      add_norm_backward<T>(ds, dw ? &dw->norm2 : nullptr, dout, w.norm2, d.dropout, t.norm2, scratch);
  feed_forward_backward<T>(ds, dw ? &dw->linear1 : nullptr, dw ? &dw->linear2 : nullptr, dbranch, t.norm1.out,
                           w.linear1, w.linear2, d.dropout, t.ff, scratch);
  dbranch = add_norm_backward<T>(dx, dw ? &dw->norm1 : nullptr, ds, w.norm1, d.dropout, t.norm1, scratch);
  self_attention_backward<T>(dx, dw ? &dw->self_attn : nullptr, dbranch, x, key_pad, w.self_attn, ad,
                             t.self_attn, scratch, /*accumulate_dx=*/true);
}

#define HOI_INSTANTIATE(T)                                                                                 \
  template DecoderLayerW<T> bind_decoder_layer<T>(const Binder<T>&, const TransformerDims&);               \
  template EncoderLayerW<T> bind_encoder_layer<T>(const Binder<T>&, const TransformerDims&);               \
  template struct DecoderLayerTape<T>;                                                                     \
  template struct EncoderLayerTape<T>;                                                                     \
  template void decoder_layer_forward<T>(CView<T>, std::span<const KVSegment<T>>, const DecoderLayerW<T>&, \
                                         const TransformerDims&, int64_t, const RunMode&,                  \
                                         DecoderLayerTape<T>&);                                            \
  template void decoder_layer_backward<T>(                                                                 \
      View<T>, const DecoderLayerW<T>*, std::span<const KVSegmentGrad<T>>, CView<T>, CView<T>,             \
      std::span<const KVSegment<T>>, const DecoderLayerW<T>&, const TransformerDims&, int64_t,             \
      const DecoderLayerTape<T>&, Arena&);                                                                 \
  template void encoder_layer_forward<T>(CView<T>, const uint8_t*, const EncoderLayerW<T>&,                \
                                         const TransformerDims&, int64_t, const RunMode&,                  \
                                         EncoderLayerTape<T>&);                                            \
  template void encoder_layer_backward<T>(View<T>, const EncoderLayerW<T>*, CView<T>, CView<T>,            \
                                          const uint8_t*, const EncoderLayerW<T>&, const TransformerDims&, \
                                          int64_t, const EncoderLayerTape<T>&, Arena&);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::nn
