// The training objective of spec 6.2: per sample, the mean squared error between the predicted and
// the clean x0 over its pred_len x features values (the reference's masked MSE with an all-ones mask).
#pragma once

#include <span>

#include "nn/tensor.h"

namespace hoidini::diffusion {

// pred, target [B, ...] -> loss[b] = mean over sample b of (pred - target)^2 (accumulated in double).
template <class T>
void x0_loss(std::span<double> loss, nn::CView<T> pred, nn::CView<T> target);

// d_pred = d_loss[b] * 2 (pred - target) / n per sample (written, not accumulated).
template <class T>
void x0_loss_backward(nn::View<T> d_pred, nn::CView<T> pred, nn::CView<T> target,
                      std::span<const double> d_loss);

}  // namespace hoidini::diffusion
