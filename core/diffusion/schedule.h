// The diffusion schedule of spec 6.1 and the training objective of spec 6.2.
//
// Cosine schedule for T steps (the reference's betas_for_alpha_bar):
//   abar(s) = cos^2((s + 0.008) / 1.008 * pi / 2),  beta_i = min(1 - abar((i+1)/T) / abar(i/T), 0.999),
//   alpha_bar_t = prod_{i <= t} (1 - beta_i),  t = 0..T-1.
// The network predicts x0 (normalised features); x_t = sqrt(alpha_bar_t) x0 + sqrt(1 - alpha_bar_t) eps.
// Tables are double (the reference keeps them in float64 and casts at use).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "nn/tensor.h"

namespace hoidini::diffusion {

using nn::CView;
using nn::View;

class Schedule {
 public:
  // T >= 1 steps of the cosine schedule.
  static Schedule cosine(int64_t steps);

  int64_t steps() const { return static_cast<int64_t>(betas_.size()); }
  const std::vector<double>& betas() const { return betas_; }
  const std::vector<double>& alpha_bar() const { return alpha_bar_; }
  const std::vector<double>& sqrt_alpha_bar() const { return sqrt_ab_; }
  const std::vector<double>& sqrt_one_minus_alpha_bar() const { return sqrt_1mab_; }
  // alpha_bar_t for t in [-1, T): alpha_bar_{-1} = 1 (DDIM's last step lands on x0).
  double alpha_bar_at(int64_t t) const;

  // x_t = sqrt(alpha_bar_t) x0 + sqrt(1 - alpha_bar_t) eps, element-wise over any shape; x_t may alias.
  template <class T>
  void q_sample(View<T> x_t, CView<T> x0, int64_t t, CView<T> eps) const;

 private:
  std::vector<double> betas_, alpha_bar_, sqrt_ab_, sqrt_1mab_;
};

// The x0 objective per sample: loss[b] = sum (pred - target)^2 / (P * F) over the predicted frames
// of pred, target [B, P, F] (the reference's masked MSE with an all-ones mask). The batch loss is
// the mean of loss[] (the trainer's choice of weights).
template <class T>
void x0_loss(std::span<double> loss, CView<T> pred, CView<T> target);
// d_pred[b] = d_loss[b] * 2 (pred - target) / (P * F).
template <class T>
void x0_loss_backward(View<T> d_pred, CView<T> pred, CView<T> target, std::span<const double> d_loss);

}  // namespace hoidini::diffusion
