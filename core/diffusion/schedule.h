// The diffusion noise schedule and forward noising (spec 6.1): the cosine schedule of improved DDPM,
// alpha_bar(s) = cos^2((s + 0.008) / 1.008 * pi / 2), beta_i = min(1 - alpha_bar((i+1)/T) / alpha_bar(i/T),
// 0.999), alphas_cumprod = prod(1 - beta). The network sees integer t in [0, T).
#pragma once

#include <cstdint>
#include <vector>

#include "nn/tensor.h"

namespace hoidini::diffusion {

class Schedule {
 public:
  static Schedule cosine(int64_t steps);

  int64_t steps() const { return static_cast<int64_t>(betas_.size()); }
  const std::vector<double>& betas() const { return betas_; }
  const std::vector<double>& alphas_cumprod() const { return alphas_cumprod_; }

  // x_t = sqrt(alpha_bar_t) x0 + sqrt(1 - alpha_bar_t) noise, element-wise (same shapes).
  template <class T>
  void q_sample(nn::View<T> x_t, nn::CView<T> x0, int64_t t, nn::CView<T> noise) const;

 private:
  std::vector<double> betas_, alphas_cumprod_;
};

}  // namespace hoidini::diffusion
