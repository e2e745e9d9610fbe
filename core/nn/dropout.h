// Inverted dropout (training only): y = x * keep / (1 - p).
// The keep mask is a counter-based draw keyed by `key`, so it is the same whatever the thread
// count, and a forward re-run with the same key (gradient checks, recompute-per-step) reproduces it.
#pragma once

#include <cstdint>

#include "nn/tensor.h"

namespace hoidini::nn {

template <class T>
void dropout_forward(View<T> y, View<uint8_t> keep, CView<T> x, double p, uint64_t key);
template <class T>
void dropout_backward(View<T> dx, CView<T> dy, CView<uint8_t> keep, double p);

}  // namespace hoidini::nn
