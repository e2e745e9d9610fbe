#include "nn/guided_denoiser.h"

#include <cstring>

namespace hoidini::nn {

template <class T>
GuidedDenoiser<T>::GuidedDenoiser(const Cphoi<T>& net, const CphoiMemory<T>& mem, double scale)
    : net_(net), mem_(mem), scale_(scale), guided_(scale != 1.0) {
  const int64_t rows = mem.rows.size();
  batch_ = guided_ ? rows / 2 : rows;
  // A guided memory holds [cond 0..B-1, uncond 0..B-1] on the same samples.
  for (int64_t r = 0; r < rows; ++r) {
    const bool uncond_row = guided_ && r >= batch_;
    HOI_CHECK(mem.rows.text_null[r] == uncond_row && mem.rows.source[r] == (uncond_row ? r - batch_ : r),
              "guided denoiser: the memory rows are not ",
              guided_ ? "MemoryRows::guided" : "MemoryRows::plain", " (guidance scale ", scale, ")");
  }
}

template <class T>
void GuidedDenoiser<T>::forward(View<T> x0, CView<T> x_t, CView<T> prefix, int64_t t, Arena& arena,
                                CphoiTape<T>* tape) const {
  const auto& cfg = net_.config();
  const int64_t B = batch_, P = cfg.pred_len, C = cfg.context_len, F = cfg.n_feats;
  check_shape(x_t.shape, Shape{B, P, F}, "guided denoiser x_t");
  check_shape(prefix.shape, Shape{B, C, F}, "guided denoiser prefix");
  std::vector<int64_t> ts(mem_.rows.size(), t);
  if (!guided_) {
    net_.forward(x0, x_t, prefix, ts.data(), mem_, RunMode{}, arena, tape);
    return;
  }
  // Inputs for the 2B rows; with a tape they must stay alive, so they live in the arena either way.
  const Arena::Mark mark = arena.mark();
  View<T> x2 = arena.alloc<T>({2 * B, P, F});
  View<T> p2 = arena.alloc<T>({2 * B, C, F});
  View<T> out2 = arena.alloc<T>({2 * B, P, F});
  for (int k = 0; k < 2; ++k) {
    std::memcpy(x2.data + k * B * P * F, x_t.data, sizeof(T) * B * P * F);
    std::memcpy(p2.data + k * B * C * F, prefix.data, sizeof(T) * B * C * F);
  }
  net_.forward(out2, x2, p2, ts.data(), mem_, RunMode{}, arena, tape);
  const T s = T(scale_);
  const int64_t n = B * P * F;
  for (int64_t i = 0; i < n; ++i) {
    const T c = out2.data[i], u = out2.data[n + i];
    x0.data[i] = u + s * (c - u);
  }
  if (!tape) arena.reset(mark);
}

template <class T>
void GuidedDenoiser<T>::backward(View<T> d_xt, CView<T> d_x0, const CphoiTape<T>& tape,
                                 Arena& scratch) const {
  const auto& cfg = net_.config();
  const int64_t B = batch_, P = cfg.pred_len, F = cfg.n_feats;
  if (!guided_) {
    net_.backward(d_xt, d_x0, mem_, tape, /*param_grads=*/false, scratch);
    return;
  }
  ArenaScope scope(scratch);
  const int64_t n = B * P * F;
  View<T> d_out2 = scratch.alloc<T>({2 * B, P, F});
  const T s = T(scale_);
  for (int64_t i = 0; i < n; ++i) {
    d_out2.data[i] = s * d_x0.data[i];
    d_out2.data[n + i] = (T(1) - s) * d_x0.data[i];
  }
  View<T> d_x2 = scratch.alloc<T>({2 * B, P, F});
  net_.backward(d_x2, d_out2, mem_, tape, /*param_grads=*/false, scratch);
  for (int64_t i = 0; i < n; ++i) d_xt.data[i] = d_x2.data[i] + d_x2.data[n + i];
}

template class GuidedDenoiser<float>;
template class GuidedDenoiser<double>;

}  // namespace hoidini::nn
