#include "nn/activations.h"

#include <Eigen/Core>
#include <unsupported/Eigen/SpecialFunctions>

namespace hoidini::nn {

namespace {
template <class T>
using Arr = Eigen::Map<Eigen::Array<T, Eigen::Dynamic, 1>>;
template <class T>
using CArr = Eigen::Map<const Eigen::Array<T, Eigen::Dynamic, 1>>;

// Runs f(offset, count) over chunks in parallel; Eigen array expressions inside stay vectorised.
template <class F>
void for_chunks(int64_t n, F&& f) {
  constexpr int64_t kChunk = 8192;
  const int64_t chunks = (n + kChunk - 1) / kChunk;
#pragma omp parallel for schedule(static) if (chunks > 1)
  for (int64_t c = 0; c < chunks; ++c) {
    const int64_t o = c * kChunk;
    f(o, std::min(kChunk, n - o));
  }
}

template <class T>
void check_same(const Shape& a, const Shape& b, const char* what) {
  HOI_CHECK(a.numel() == b.numel(), what, ": sizes differ (", a.str(), " vs ", b.str(), ")");
}
}  // namespace

template <class T>
void gelu_forward(View<T> y, CView<T> x) {
  check_same<T>(y.shape, x.shape, "gelu");
  for_chunks(x.numel(), [&](int64_t o, int64_t n) {
    CArr<T> a(x.data + o, n);
    Arr<T>(y.data + o, n) = T(0.5) * a * (T(1) + (a * T(M_SQRT1_2)).erf());
  });
}

template <class T>
void gelu_backward(View<T> dx, CView<T> dy, CView<T> x) {
  check_same<T>(dx.shape, x.shape, "gelu backward");
  const T inv_sqrt_2pi = T(0.5 * M_2_SQRTPI * M_SQRT1_2);
  for_chunks(x.numel(), [&](int64_t o, int64_t n) {
    CArr<T> a(x.data + o, n);
    const auto cdf = T(0.5) * (T(1) + (a * T(M_SQRT1_2)).erf());
    const auto pdf = inv_sqrt_2pi * (T(-0.5) * a * a).exp();
    Arr<T>(dx.data + o, n) = CArr<T>(dy.data + o, n) * (cdf + a * pdf);
  });
}

template <class T>
void silu_forward(View<T> y, CView<T> x) {
  check_same<T>(y.shape, x.shape, "silu");
  for_chunks(x.numel(), [&](int64_t o, int64_t n) {
    CArr<T> a(x.data + o, n);
    Arr<T>(y.data + o, n) = a * a.logistic();
  });
}

template <class T>
void silu_backward(View<T> dx, CView<T> dy, CView<T> x) {
  check_same<T>(dx.shape, x.shape, "silu backward");
  for_chunks(x.numel(), [&](int64_t o, int64_t n) {
    CArr<T> a(x.data + o, n);
    const auto s = a.logistic();
    Arr<T>(dx.data + o, n) = CArr<T>(dy.data + o, n) * s * (T(1) + a * (T(1) - s));
  });
}

template <class T>
void relu_forward(View<T> y, CView<T> x) {
  check_same<T>(y.shape, x.shape, "relu");
  for_chunks(x.numel(),
             [&](int64_t o, int64_t n) { Arr<T>(y.data + o, n) = CArr<T>(x.data + o, n).max(T(0)); });
}

template <class T>
void relu_backward(View<T> dx, CView<T> dy, CView<T> x) {
  check_same<T>(dx.shape, x.shape, "relu backward");
  for_chunks(x.numel(), [&](int64_t o, int64_t n) {
    Arr<T>(dx.data + o, n) = (CArr<T>(x.data + o, n) > T(0)).select(CArr<T>(dy.data + o, n), T(0));
  });
}

#define HOI_INSTANTIATE(T)                                     \
  template void gelu_forward<T>(View<T>, CView<T>);            \
  template void gelu_backward<T>(View<T>, CView<T>, CView<T>); \
  template void silu_forward<T>(View<T>, CView<T>);            \
  template void silu_backward<T>(View<T>, CView<T>, CView<T>); \
  template void relu_forward<T>(View<T>, CView<T>);            \
  template void relu_backward<T>(View<T>, CView<T>, CView<T>);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::nn
