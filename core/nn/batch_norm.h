// BatchNorm1d over the rows of [M, C] (PyTorch nn.BatchNorm1d on [N, C] input).
// Training mode normalises with the batch statistics (biased variance) and updates the running
// statistics with the unbiased variance; eval mode uses the running statistics.
#pragma once

#include "nn/param_store.h"
#include "nn/tensor.h"

namespace hoidini::nn {

template <class T>
struct BatchNormW {
  View<T> weight, bias;               // [C], trainable
  View<T> running_mean, running_var;  // [C], buffers
  T eps = T(1e-5);
  T momentum = T(0.1);
};

template <class T>
BatchNormW<T> bind_batch_norm(const Binder<T>& b, int64_t c);

// saved_mean / saved_rstd [C] receive the statistics actually used (batch or running) for backward.
// In training mode the running statistics of p are updated in place.
template <class T>
void batch_norm_forward(View<T> y, View<T> saved_mean, View<T> saved_rstd, CView<T> x, const BatchNormW<T>& p,
                        bool training);

template <class T>
void batch_norm_backward(View<T> dx, const BatchNormW<T>* dp, CView<T> dy, CView<T> x, CView<T> saved_mean,
                         CView<T> saved_rstd, const BatchNormW<T>& p, bool training);

}  // namespace hoidini::nn
