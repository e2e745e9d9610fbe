#include "nn/guided_denoiser.h"

namespace hoidini::nn {

template <class T>
GuidedDenoiser<T>::GuidedDenoiser(const Cphoi<T>& net, const CphoiMemory<T>& mem, double scale)
    : net_(net), mem_(mem), scale_(scale), guided_(scale != 1.0) {
  const int64_t rows = mem.rows.size();
  HOI_CHECK(!guided_ || rows % 2 == 0, "guided denoiser: a guided memory has an even number of rows, got ",
            rows);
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
  check_shape(x0.shape, Shape{B, P, F}, "guided denoiser x0");
  std::vector<int64_t> ts(mem_.rows.size(), t);
  if (!guided_) {
    net_.forward(x0, x_t, prefix, ts.data(), mem_, RunMode{}, arena, tape);
    return;
  }
  // The memory's rows read each sample twice (cond, uncond); only the 2B outputs are extra.
  // Without a tape they are released at once; with one they sit below it until it is released.
  const Arena::Mark mark = arena.mark();
  View<T> out2 = arena.alloc<T>({2 * B, P, F});
  net_.forward(out2, x_t, prefix, ts.data(), mem_, RunMode{}, arena, tape);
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
  check_shape(d_x0.shape, Shape{B, P, F}, "guided denoiser d_x0");
  HOI_CHECK(!d_xt.empty(), "guided denoiser backward: d_xt is required");
  check_shape(d_xt.shape, Shape{B, P, F}, "guided denoiser d_xt");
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
  // Both rows of a sample add into its d_xt.
  net_.backward(d_xt, d_out2, mem_, tape, /*param_grads=*/false, scratch);
}

template class GuidedDenoiser<float>;
template class GuidedDenoiser<double>;

}  // namespace hoidini::nn
