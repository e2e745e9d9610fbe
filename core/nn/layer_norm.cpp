#include "nn/layer_norm.h"

#include <cmath>
#include <vector>

#include <omp.h>

namespace hoidini::nn {

template <class T>
LayerNormW<T> bind_layer_norm(const Binder<T>& b, int64_t c, double eps) {
  return {b.param("weight", {c}), b.param("bias", {c}), T(eps)};
}

template <class T>
void layer_norm_forward(View<T> y, View<T> mean, View<T> rstd, CView<T> x, const LayerNormW<T>& p) {
  const int64_t m = x.rows(), c = x.cols();
  HOI_CHECK(p.weight.numel() == c && y.numel() == x.numel(), "layer_norm: input ", x.shape.str(),
            " vs weight ", p.weight.shape.str());
  const T* w = p.weight.data;
  const T* b = p.bias.data;
#pragma omp parallel for schedule(static) if (m * c > 16384)
  for (int64_t r = 0; r < m; ++r) {
    const T* xr = x.data + r * c;
    T* yr = y.data + r * c;
    // Two passes (mean, then variance of the centred values) avoid cancellation.
    T mu = 0;
    for (int64_t i = 0; i < c; ++i) mu += xr[i];
    mu /= T(c);
    T var = 0;
    for (int64_t i = 0; i < c; ++i) var += (xr[i] - mu) * (xr[i] - mu);
    var /= T(c);
    const T rs = T(1) / std::sqrt(var + p.eps);
    for (int64_t i = 0; i < c; ++i) yr[i] = (xr[i] - mu) * rs * w[i] + b[i];
    if (!mean.empty()) mean.data[r] = mu;
    if (!rstd.empty()) rstd.data[r] = rs;
  }
}

template <class T>
void layer_norm_backward(View<T> dx, const LayerNormW<T>* dp, CView<T> dy, CView<T> x, CView<T> mean,
                         CView<T> rstd, const LayerNormW<T>& p) {
  const int64_t m = x.rows(), c = x.cols();
  HOI_CHECK(dy.numel() == x.numel() && mean.numel() == m && rstd.numel() == m, "layer_norm backward: shapes");
  const T* w = p.weight.data;
  // Weight gradients first, so dx may alias dy.
  if (dp) {
    // Per-thread partial sums, combined in thread order: deterministic for a fixed thread count.
    const int nt = (m * c > 16384) ? omp_get_max_threads() : 1;
    std::vector<T> part(static_cast<size_t>(nt) * 2 * c, T(0));
#pragma omp parallel num_threads(nt)
    {
      T* pw = part.data() + static_cast<size_t>(omp_get_thread_num()) * 2 * c;
      T* pb = pw + c;
#pragma omp for schedule(static)
      for (int64_t r = 0; r < m; ++r) {
        const T* xr = x.data + r * c;
        const T* gr = dy.data + r * c;
        const T mu = mean.data[r], rs = rstd.data[r];
        for (int64_t i = 0; i < c; ++i) {
          pw[i] += gr[i] * (xr[i] - mu) * rs;
          pb[i] += gr[i];
        }
      }
    }
    for (int t = 0; t < nt; ++t)
      for (int64_t i = 0; i < c; ++i) {
        dp->weight.data[i] += part[static_cast<size_t>(t) * 2 * c + i];
        dp->bias.data[i] += part[static_cast<size_t>(t) * 2 * c + c + i];
      }
  }
  if (!dx.empty()) {
#pragma omp parallel for schedule(static) if (m * c > 16384)
    for (int64_t r = 0; r < m; ++r) {
      const T* xr = x.data + r * c;
      const T* gr = dy.data + r * c;
      T* dr = dx.data + r * c;
      const T mu = mean.data[r], rs = rstd.data[r];
      T sum_g = 0, sum_gx = 0;  // sums of (dy*w) and (dy*w*xhat) over the row
      for (int64_t i = 0; i < c; ++i) {
        const T g = gr[i] * w[i];
        sum_g += g;
        sum_gx += g * (xr[i] - mu) * rs;
      }
      sum_g /= T(c);
      sum_gx /= T(c);
      for (int64_t i = 0; i < c; ++i) {
        const T xhat = (xr[i] - mu) * rs;
        dr[i] = rs * (gr[i] * w[i] - sum_g - xhat * sum_gx);
      }
    }
  }
}

#define HOI_INSTANTIATE(T)                                                                          \
  template LayerNormW<T> bind_layer_norm<T>(const Binder<T>&, int64_t, double);                     \
  template void layer_norm_forward<T>(View<T>, View<T>, View<T>, CView<T>, const LayerNormW<T>&);   \
  template void layer_norm_backward<T>(View<T>, const LayerNormW<T>*, CView<T>, CView<T>, CView<T>, \
                                       CView<T>, const LayerNormW<T>&);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::nn
