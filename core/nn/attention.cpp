#include "nn/attention.h"

#include <cmath>
#include <limits>
#include <vector>

#include <omp.h>

#include <Eigen/Core>

#include "nn/gemm.h"

namespace hoidini::nn {

template <class T>
MhaW<T> bind_mha(const Binder<T>& b, int64_t dim, int64_t heads) {
  HOI_CHECK(heads > 0 && dim % heads == 0, "attention: dim ", dim, " is not divisible by heads ", heads);
  MhaW<T> w;
  w.in_proj_weight = b.param("in_proj_weight", {3 * dim, dim});
  w.in_proj_bias = b.param("in_proj_bias", {3 * dim});
  w.out_proj = bind_linear(b.scope("out_proj"), dim, dim);
  w.heads = heads;
  return w;
}

template <class T>
AttentionTape<T> AttentionTape<T>::alloc(Arena& a, int64_t B, int64_t tq, int64_t nk, int64_t d,
                                         int64_t heads, bool self, bool dropout) {
  AttentionTape t;
  t.q_or_qkv = a.alloc<T>({B * tq, self ? 3 * d : d});
  t.probs = a.alloc<T>({B, heads, tq, nk});
  if (dropout) {
    t.keep = a.alloc<uint8_t>({B, heads, tq, nk});
    t.probs_drop = a.alloc<T>({B, heads, tq, nk});
  }
  t.ctx = a.alloc<T>({B * tq, d});
  return t;
}

namespace {

template <class T>
int64_t total_len(std::span<const KVSegment<T>> segs) {
  int64_t n = 0;
  for (const auto& s : segs) n += s.len;
  return n;
}

// Scaled dot-product attention for every (batch, head): probs = softmax(q k^T / sqrt(dh)) with
// padded keys masked out, ctx = dropout(probs) v.
template <class T>
void core_forward(T* ctx, const T* q, int64_t ld_q, std::span<const KVSegment<T>> segs,
                  const AttentionDims& dims, int64_t d, const RunMode& mode, AttentionTape<T>& tape) {
  const int64_t B = dims.batch, tq = dims.tq, H = dims.heads, dh = d / H, nk = total_len(segs);
  HOI_CHECK(nk > 0, "attention: no keys to attend to");
  check_shape(tape.probs.shape, Shape{B, H, tq, nk}, "attention weights");
  const T scale = T(1) / std::sqrt(T(dh));
  const bool drop = mode.training && dims.dropout > 0.0;
  HOI_CHECK(!drop || !tape.keep.empty(), "attention: dropout in training needs a tape with a keep mask");
  const T keep_scale = T(1.0 / (1.0 - dims.dropout));
  const uint64_t key = mode.key(0xA77E);
  tape.dropout_applied = drop;
#pragma omp parallel for schedule(static)
  for (int64_t bh = 0; bh < B * H; ++bh) {
    const int64_t b = bh / H, h = bh % H;
    T* p = tape.probs.data + bh * tq * nk;
    const MatRef<const T> qm{q + b * tq * ld_q + h * dh, tq, dh, ld_q};
    int64_t col = 0;
    for (const auto& s : segs) {
      const MatRef<const T> km{s.k + b * s.batch_stride + h * dh, s.len, dh, s.ld};
      gemm<T>(Op::N, Op::T, scale, qm, km, T(0), {p + col, tq, s.len, nk});
      if (s.pad)
        for (int64_t j = 0; j < s.len; ++j)
          if (s.pad[b * s.len + j])
            for (int64_t i = 0; i < tq; ++i) p[i * nk + col + j] = -std::numeric_limits<T>::infinity();
      col += s.len;
    }
    for (int64_t i = 0; i < tq; ++i) {
      Eigen::Map<Eigen::Array<T, 1, Eigen::Dynamic>> row(p + i * nk, nk);
      const T mx = row.maxCoeff();
      if (mx == -std::numeric_limits<T>::infinity()) {  // every key padded: attend to nothing
        row.setZero();
        continue;
      }
      row = (row - mx).exp();
      row /= row.sum();
    }
    const T* applied = p;
    if (drop) {
      T* pd = tape.probs_drop.data + bh * tq * nk;
      uint8_t* keep = tape.keep.data + bh * tq * nk;
      for (int64_t i = 0; i < tq * nk; ++i) {
        keep[i] = counter_uniform(key, static_cast<uint64_t>(bh * tq * nk + i)) >= dims.dropout;
        pd[i] = keep[i] ? p[i] * keep_scale : T(0);
      }
      applied = pd;
    }
    const MatRef<T> cm{ctx + b * tq * d + h * dh, tq, dh, d};
    col = 0;
    for (const auto& s : segs) {
      const MatRef<const T> vm{s.v + b * s.batch_stride + h * dh, s.len, dh, s.ld};
      gemm<T>(Op::N, Op::N, T(1), {applied + col, tq, s.len, nk}, vm, col == 0 ? T(0) : T(1), cm);
      col += s.len;
    }
  }
}

// Backward of core_forward: dq (row stride ld_dq) written; per-segment dk / dv written where given.
template <class T>
void core_backward(T* dq, int64_t ld_dq, std::span<const KVSegmentGrad<T>> dsegs, const T* dctx, const T* q,
                   int64_t ld_q, std::span<const KVSegment<T>> segs, const AttentionDims& dims, int64_t d,
                   const AttentionTape<T>& tape, Arena& scratch) {
  const int64_t B = dims.batch, tq = dims.tq, H = dims.heads, dh = d / H, nk = total_len(segs);
  check_shape(tape.probs.shape, Shape{B, H, tq, nk}, "attention backward weights");
  // Each (batch, head) writes its own block of dk/dv; segments shared across the batch would race.
  for (size_t si = 0; si < dsegs.size(); ++si)
    HOI_CHECK(
        B == 1 || segs[si].batch_stride >= segs[si].len * segs[si].ld || !(dsegs[si].dk || dsegs[si].dv),
        "attention backward: key/value gradients of a segment shared across the batch are not supported");
  const T scale = T(1) / std::sqrt(T(dh));
  const bool drop = tape.dropout_applied;
  const T keep_scale = T(1.0 / (1.0 - dims.dropout));
  ArenaScope scope(scratch);
  const int nt = omp_get_max_threads();
  View<T> dp_all = scratch.alloc<T>({nt, tq * nk});
#pragma omp parallel for schedule(static)
  for (int64_t bh = 0; bh < B * H; ++bh) {
    const int64_t b = bh / H, h = bh % H;
    const T* p = tape.probs.data + bh * tq * nk;
    const T* applied = drop ? tape.probs_drop.data + bh * tq * nk : p;
    T* dp = dp_all.data + omp_get_thread_num() * tq * nk;
    const MatRef<const T> dcm{dctx + b * tq * d + h * dh, tq, dh, d};
    int64_t col = 0;
    for (size_t si = 0; si < segs.size(); ++si) {
      const auto& s = segs[si];
      const MatRef<const T> vm{s.v + b * s.batch_stride + h * dh, s.len, dh, s.ld};
      gemm<T>(Op::N, Op::T, T(1), dcm, vm, T(0), {dp + col, tq, s.len, nk});
      if (!dsegs.empty() && dsegs[si].dv)
        gemm<T>(Op::T, Op::N, T(1), {applied + col, tq, s.len, nk}, dcm, T(0),
                {dsegs[si].dv + b * s.batch_stride + h * dh, s.len, dh, s.ld});
      col += s.len;
    }
    if (drop) {
      const uint8_t* keep = tape.keep.data + bh * tq * nk;
      for (int64_t i = 0; i < tq * nk; ++i) dp[i] = keep[i] ? dp[i] * keep_scale : T(0);
    }
    // Softmax backward: ds = p * (dp - sum(p * dp)) per row.
    for (int64_t i = 0; i < tq; ++i) {
      Eigen::Map<const Eigen::Array<T, 1, Eigen::Dynamic>> pr(p + i * nk, nk);
      Eigen::Map<Eigen::Array<T, 1, Eigen::Dynamic>> gr(dp + i * nk, nk);
      const T dot = (pr * gr).sum();
      gr = pr * (gr - dot);
    }
    const MatRef<const T> qm{q + b * tq * ld_q + h * dh, tq, dh, ld_q};
    const MatRef<T> dqm{dq + b * tq * ld_dq + h * dh, tq, dh, ld_dq};
    col = 0;
    for (size_t si = 0; si < segs.size(); ++si) {
      const auto& s = segs[si];
      const MatRef<const T> km{s.k + b * s.batch_stride + h * dh, s.len, dh, s.ld};
      const MatRef<const T> ds{dp + col, tq, s.len, nk};
      gemm<T>(Op::N, Op::N, scale, ds, km, col == 0 ? T(0) : T(1), dqm);
      if (!dsegs.empty() && dsegs[si].dk)
        gemm<T>(Op::T, Op::N, scale, ds, qm, T(0),
                {dsegs[si].dk + b * s.batch_stride + h * dh, s.len, dh, s.ld});
      col += s.len;
    }
  }
}

}  // namespace

template <class T>
void self_attention_forward(View<T> y, CView<T> x, const uint8_t* key_pad, const MhaW<T>& w,
                            const AttentionDims& dims, const RunMode& mode, AttentionTape<T>& tape) {
  const int64_t d = w.dim();
  HOI_CHECK(dims.heads == w.heads, "attention: ", dims.heads, " heads requested, the weights have ", w.heads);
  HOI_CHECK(x.rows() == dims.batch * dims.tq && x.cols() == d, "self-attention: input ", x.shape.str(),
            " does not fit batch ", dims.batch, " x ", dims.tq, " x ", d);
  linear_forward<T>(tape.q_or_qkv, x, w.qkv());
  const T* qkv = tape.q_or_qkv.data;
  const KVSegment<T> seg{qkv + d, qkv + 2 * d, dims.tq, 3 * d, dims.tq * 3 * d, key_pad};
  core_forward<T>(tape.ctx.data, qkv, 3 * d, std::span(&seg, 1), dims, d, mode, tape);
  linear_forward<T>(y, tape.ctx, w.out_proj);
}

template <class T>
void self_attention_backward(View<T> dx, const MhaW<T>* dw, CView<T> dy, CView<T> x, const uint8_t* key_pad,
                             const MhaW<T>& w, const AttentionDims& dims, const AttentionTape<T>& tape,
                             Arena& scratch, bool accumulate_dx) {
  const int64_t d = w.dim(), m = x.rows();
  ArenaScope scope(scratch);
  View<T> dctx = scratch.alloc<T>({m, d});
  linear_backward<T>(dctx, dw ? &dw->out_proj : nullptr, dy, tape.ctx, w.out_proj);
  View<T> dqkv = scratch.alloc<T>({m, 3 * d});
  const T* qkv = tape.q_or_qkv.data;
  const KVSegment<T> seg{qkv + d, qkv + 2 * d, dims.tq, 3 * d, dims.tq * 3 * d, key_pad};
  const KVSegmentGrad<T> dseg{dqkv.data + d, dqkv.data + 2 * d};
  core_backward<T>(dqkv.data, 3 * d, std::span(&dseg, 1), dctx.data, qkv, 3 * d, std::span(&seg, 1), dims, d,
                   tape, scratch);
  const LinearW<T> gqkv = dw ? dw->qkv() : LinearW<T>{};
  linear_backward<T>(dx, dw ? &gqkv : nullptr, dqkv, x, w.qkv(), accumulate_dx);
}

template <class T>
void cross_attention_forward(View<T> y, CView<T> x, std::span<const KVSegment<T>> mem, const MhaW<T>& w,
                             const AttentionDims& dims, const RunMode& mode, AttentionTape<T>& tape) {
  const int64_t d = w.dim();
  HOI_CHECK(dims.heads == w.heads, "attention: ", dims.heads, " heads requested, the weights have ", w.heads);
  HOI_CHECK(x.rows() == dims.batch * dims.tq && x.cols() == d, "cross-attention: input ", x.shape.str(),
            " does not fit batch ", dims.batch, " x ", dims.tq, " x ", d);
  linear_forward<T>(tape.q_or_qkv, x, w.q());
  core_forward<T>(tape.ctx.data, tape.q_or_qkv.data, d, mem, dims, d, mode, tape);
  linear_forward<T>(y, tape.ctx, w.out_proj);
}

template <class T>
void cross_attention_backward(View<T> dx, const MhaW<T>* dw, std::span<const KVSegmentGrad<T>> dmem,
                              CView<T> dy, CView<T> x, std::span<const KVSegment<T>> mem, const MhaW<T>& w,
                              const AttentionDims& dims, const AttentionTape<T>& tape, Arena& scratch,
                              bool accumulate_dx) {
  const int64_t d = w.dim(), m = x.rows();
  HOI_CHECK(dmem.empty() || dmem.size() == mem.size(), "cross-attention backward: one gradient per segment");
  ArenaScope scope(scratch);
  View<T> dctx = scratch.alloc<T>({m, d});
  linear_backward<T>(dctx, dw ? &dw->out_proj : nullptr, dy, tape.ctx, w.out_proj);
  View<T> dq = scratch.alloc<T>({m, d});
  core_backward<T>(dq.data, d, dmem, dctx.data, tape.q_or_qkv.data, d, mem, dims, d, tape, scratch);
  const LinearW<T> gq = dw ? dw->q() : LinearW<T>{};
  linear_backward<T>(dx, dw ? &gq : nullptr, dq, x, w.q(), accumulate_dx);
}

template <class T>
void project_kv_forward(View<T> kv, CView<T> m, const MhaW<T>& w) {
  linear_forward<T>(kv, m, w.kv());
}

template <class T>
void project_kv_backward(View<T> dm, const MhaW<T>* dw, CView<T> dkv, CView<T> m, const MhaW<T>& w,
                         bool accumulate_dm) {
  const LinearW<T> gkv = dw ? dw->kv() : LinearW<T>{};
  linear_backward<T>(dm, dw ? &gkv : nullptr, dkv, m, w.kv(), accumulate_dm);
}

#define HOI_INSTANTIATE(T)                                                                                   \
  template MhaW<T> bind_mha<T>(const Binder<T>&, int64_t, int64_t);                                          \
  template struct AttentionTape<T>;                                                                          \
  template void self_attention_forward<T>(View<T>, CView<T>, const uint8_t*, const MhaW<T>&,                 \
                                          const AttentionDims&, const RunMode&, AttentionTape<T>&);          \
  template void self_attention_backward<T>(View<T>, const MhaW<T>*, CView<T>, CView<T>, const uint8_t*,      \
                                           const MhaW<T>&, const AttentionDims&, const AttentionTape<T>&,    \
                                           Arena&, bool);                                                    \
  template void cross_attention_forward<T>(View<T>, CView<T>, std::span<const KVSegment<T>>, const MhaW<T>&, \
                                           const AttentionDims&, const RunMode&, AttentionTape<T>&);         \
  template void cross_attention_backward<T>(View<T>, const MhaW<T>*, std::span<const KVSegmentGrad<T>>,      \
                                            CView<T>, CView<T>, std::span<const KVSegment<T>>,               \
                                            const MhaW<T>&, const AttentionDims&, const AttentionTape<T>&,   \
                                            Arena&, bool);                                                   \
  template void project_kv_forward<T>(View<T>, CView<T>, const MhaW<T>&);                                    \
  template void project_kv_backward<T>(View<T>, const MhaW<T>*, CView<T>, CView<T>, const MhaW<T>&, bool);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::nn
