#include "nn/batch_norm.h"

#include <cmath>
#include <vector>

namespace hoidini::nn {

template <class T>
BatchNormW<T> bind_batch_norm(const Binder<T>& b, int64_t c) {
  BatchNormW<T> w;
  w.weight = b.param("weight", {c});
  w.bias = b.param("bias", {c});
  w.running_mean = b.param("running_mean", {c}, /*trainable=*/false);
  w.running_var = b.param("running_var", {c}, /*trainable=*/false);
  return w;
}

template <class T>
void batch_norm_forward(View<T> y, View<T> saved_mean, View<T> saved_rstd, CView<T> x, const BatchNormW<T>& p,
                        bool training) {
  const int64_t m = x.rows(), c = x.cols();
  HOI_CHECK(
      p.weight.numel() == c && saved_mean.numel() == c && saved_rstd.numel() == c && y.numel() == x.numel(),
      "batch_norm: input ", x.shape.str(), " vs weight ", p.weight.shape.str());
  T* mu = saved_mean.data;
  T* rs = saved_rstd.data;
  if (training) {
    HOI_CHECK(m > 1, "batch_norm: training mode needs more than one row, got ", m);
    std::vector<T> var(c, T(0));
    for (int64_t i = 0; i < c; ++i) mu[i] = 0;
    for (int64_t r = 0; r < m; ++r)
      for (int64_t i = 0; i < c; ++i) mu[i] += x.data[r * c + i];
    for (int64_t i = 0; i < c; ++i) mu[i] /= T(m);
    for (int64_t r = 0; r < m; ++r)
      for (int64_t i = 0; i < c; ++i) {
        const T d = x.data[r * c + i] - mu[i];
        var[i] += d * d;
      }
    for (int64_t i = 0; i < c; ++i) {
      const T biased = var[i] / T(m);
      rs[i] = T(1) / std::sqrt(biased + p.eps);
      p.running_mean.data[i] = (T(1) - p.momentum) * p.running_mean.data[i] + p.momentum * mu[i];
      p.running_var.data[i] = (T(1) - p.momentum) * p.running_var.data[i] + p.momentum * var[i] / T(m - 1);
    }
  } else {
    for (int64_t i = 0; i < c; ++i) {
      mu[i] = p.running_mean.data[i];
      rs[i] = T(1) / std::sqrt(p.running_var.data[i] + p.eps);
    }
  }
  const T* w = p.weight.data;
  const T* b = p.bias.data;
#pragma omp parallel for schedule(static) if (m * c > 32768)
  for (int64_t r = 0; r < m; ++r)
    for (int64_t i = 0; i < c; ++i) y.data[r * c + i] = (x.data[r * c + i] - mu[i]) * rs[i] * w[i] + b[i];
}

template <class T>
void batch_norm_backward(View<T> dx, const BatchNormW<T>* dp, CView<T> dy, CView<T> x, CView<T> saved_mean,
                         CView<T> saved_rstd, const BatchNormW<T>& p, bool training) {
  const int64_t m = x.rows(), c = x.cols();
  const T* mu = saved_mean.data;
  const T* rs = saved_rstd.data;
  // sum_g = sum_r dy, sum_gx = sum_r dy * xhat (per channel): the weight gradients, and the
  // correction terms of the training-mode input gradient.
  std::vector<T> sum_g(c, T(0)), sum_gx(c, T(0));
  for (int64_t r = 0; r < m; ++r)
    for (int64_t i = 0; i < c; ++i) {
      const T g = dy.data[r * c + i];
      sum_g[i] += g;
      sum_gx[i] += g * (x.data[r * c + i] - mu[i]) * rs[i];
    }
  if (dp) {
    for (int64_t i = 0; i < c; ++i) {
      dp->weight.data[i] += sum_gx[i];
      dp->bias.data[i] += sum_g[i];
    }
  }
  if (dx.empty()) return;
  const T* w = p.weight.data;
#pragma omp parallel for schedule(static) if (m * c > 32768)
  for (int64_t r = 0; r < m; ++r)
    for (int64_t i = 0; i < c; ++i) {
      const T g = dy.data[r * c + i];
      if (training) {
        const T xhat = (x.data[r * c + i] - mu[i]) * rs[i];
        dx.data[r * c + i] = w[i] * rs[i] * (g - sum_g[i] / T(m) - xhat * sum_gx[i] / T(m));
      } else {
        dx.data[r * c + i] = w[i] * rs[i] * g;
      }
    }
}

#define HOI_INSTANTIATE(T)                                                                              \
  template BatchNormW<T> bind_batch_norm<T>(const Binder<T>&, int64_t);                                 \
  template void batch_norm_forward<T>(View<T>, View<T>, View<T>, CView<T>, const BatchNormW<T>&, bool); \
  template void batch_norm_backward<T>(View<T>, const BatchNormW<T>*, CView<T>, CView<T>, CView<T>,     \
                                       CView<T>, const BatchNormW<T>&, bool);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::nn
