// LayerNorm over the last dimension (PyTorch nn.LayerNorm, elementwise affine).
#pragma once

#include "nn/param_store.h"
#include "nn/tensor.h"

namespace hoidini::nn {

template <class T>
struct LayerNormW {
  View<T> weight, bias;  // [C]
  T eps = T(1e-5);
};

template <class T>
LayerNormW<T> bind_layer_norm(const Binder<T>& b, int64_t c, double eps = 1e-5);

// x [M, C] -> y [M, C]; mean and rstd [M] are saved for backward (may be empty when not needed).
template <class T>
void layer_norm_forward(View<T> y, View<T> mean, View<T> rstd, CView<T> x, const LayerNormW<T>& p);

// dx written; dp->weight/bias accumulated. Needs the forward input x and its saved mean/rstd.
template <class T>
void layer_norm_backward(View<T> dx, const LayerNormW<T>* dp, CView<T> dy, CView<T> x, CView<T> mean,
                         CView<T> rstd, const LayerNormW<T>& p);

}  // namespace hoidini::nn
