#include "diffusion/schedule.h"

#include <cmath>
#include <numbers>

namespace hoidini::diffusion {

Schedule Schedule::cosine(int64_t steps) {
  HOI_CHECK(steps >= 1, "diffusion schedule: ", steps, " steps, need at least 1");
  auto alpha_bar = [](double s) {
    const double c = std::cos((s + 0.008) / 1.008 * std::numbers::pi / 2);
    return c * c;
  };
  Schedule s;
  double prod = 1;
  for (int64_t i = 0; i < steps; ++i) {
    const double n = static_cast<double>(steps);
    const double beta = std::min(1 - alpha_bar((i + 1) / n) / alpha_bar(i / n), 0.999);
    prod *= 1 - beta;
    s.betas_.push_back(beta);
    s.alphas_cumprod_.push_back(prod);
  }
  return s;
}

template <class T>
void Schedule::q_sample(nn::View<T> x_t, nn::CView<T> x0, int64_t t, nn::CView<T> noise) const {
  HOI_CHECK(t >= 0 && t < steps(), "q_sample: timestep ", t, " outside [0, ", steps(), ")");
  HOI_CHECK(x_t.shape == x0.shape && noise.shape == x0.shape, "q_sample: shapes ", x_t.shape.str(), ", ",
            x0.shape.str(), " and ", noise.shape.str(), " differ");
  const double a = std::sqrt(alphas_cumprod_[t]), b = std::sqrt(1 - alphas_cumprod_[t]);
  for (int64_t i = 0; i < x0.numel(); ++i) x_t[i] = static_cast<T>(a * x0[i] + b * noise[i]);
}

template void Schedule::q_sample<float>(nn::View<float>, nn::CView<float>, int64_t, nn::CView<float>) const;
template void Schedule::q_sample<double>(nn::View<double>, nn::CView<double>, int64_t,
                                         nn::CView<double>) const;

}  // namespace hoidini::diffusion
