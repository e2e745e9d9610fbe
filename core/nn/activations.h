// Elementwise activations: GELU (exact erf form, PyTorch's default), SiLU, ReLU.
// Each backward takes the forward *input* x and writes dx = dy * f'(x) (dx may alias dy).
#pragma once

#include "nn/tensor.h"

namespace hoidini::nn {

template <class T>
void gelu_forward(View<T> y, CView<T> x);
template <class T>
void gelu_backward(View<T> dx, CView<T> dy, CView<T> x);

template <class T>
void silu_forward(View<T> y, CView<T> x);
template <class T>
void silu_backward(View<T> dx, CView<T> dy, CView<T> x);

template <class T>
void relu_forward(View<T> y, CView<T> x);
template <class T>
void relu_backward(View<T> dx, CView<T> dy, CView<T> x);

}  // namespace hoidini::nn
