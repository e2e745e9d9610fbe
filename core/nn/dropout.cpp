#include "nn/dropout.h"

#include "nn/rng.h"

namespace hoidini::nn {

template <class T>
void dropout_forward(View<T> y, View<uint8_t> keep, CView<T> x, double p, uint64_t key) {
  const int64_t n = x.numel();
  HOI_CHECK(y.numel() == n && keep.numel() == n, "dropout: sizes differ");
  HOI_CHECK(p >= 0.0 && p < 1.0, "dropout probability must be in [0, 1), got ", p);
  const T scale = T(1.0 / (1.0 - p));
#pragma omp parallel for schedule(static) if (n > 65536)
  for (int64_t i = 0; i < n; ++i) {
    keep.data[i] = counter_uniform(key, static_cast<uint64_t>(i)) >= p;
    y.data[i] = keep.data[i] ? x.data[i] * scale : T(0);
  }
}

template <class T>
void dropout_backward(View<T> dx, CView<T> dy, CView<uint8_t> keep, double p) {
  const int64_t n = dy.numel();
  const T scale = T(1.0 / (1.0 - p));
#pragma omp parallel for schedule(static) if (n > 65536)
  for (int64_t i = 0; i < n; ++i) dx.data[i] = keep.data[i] ? dy.data[i] * scale : T(0);
}

template void dropout_forward<float>(View<float>, View<uint8_t>, CView<float>, double, uint64_t);
template void dropout_forward<double>(View<double>, View<uint8_t>, CView<double>, double, uint64_t);
template void dropout_backward<float>(View<float>, CView<float>, CView<uint8_t>, double);
template void dropout_backward<double>(View<double>, CView<double>, CView<uint8_t>, double);

}  // namespace hoidini::nn
