// Linear layer, y = x * W^T + b, with PyTorch's (out, in) weight layout.
//
// Backward convention for every layer in core/nn: input gradients are written (overwritten),
// parameter gradients are accumulated (+=) into a GradStore that the caller zeroes. An empty view
// or a null weight-gradient pointer skips that work, so DNO's input-only backward never runs a
// weight-gradient GEMM.
#pragma once

#include "nn/param_store.h"
#include "nn/tensor.h"

namespace hoidini::nn {

template <class T>
struct LinearW {
  View<T> weight;  // [out, in]
  View<T> bias;    // [out], may be empty
  int64_t in() const { return weight.shape[1]; }
  int64_t out() const { return weight.shape[0]; }
};

template <class T>
LinearW<T> bind_linear(const Binder<T>& b, int64_t in, int64_t out, bool bias = true);

// x [M, in] -> y [M, out]. beta = 1 adds the product to what y holds (bias is added either way).
template <class T>
void linear_forward(View<T> y, CView<T> x, const LinearW<T>& p, T beta = T(0));

// dy [M, out] -> dx [M, in] (written, or added when accumulate_dx); dp->weight += dy^T x, dp->bias += sum dy.
// x is read only for the weight gradient (it may be empty when dp is null).
template <class T>
void linear_backward(View<T> dx, const LinearW<T>* dp, CView<T> dy, CView<T> x, const LinearW<T>& p,
                     bool accumulate_dx = false);

}  // namespace hoidini::nn
