#include "diffusion/schedule.h"

#include <cmath>

namespace hoidini::diffusion {

namespace {

constexpr double kMaxBeta = 0.999;

double cosine_alpha_bar(double s) {
  const double c = std::cos((s + 0.008) / 1.008 * M_PI / 2);
  return c * c;
}

template <class T>
void check_loss_args(size_t n, CView<T> pred, CView<T> target, const char* what) {
  HOI_CHECK(pred.shape.rank == 3, what, ": pred must be [B, P, F], got ", pred.shape.str());
  nn::check_shape(target.shape, pred.shape, what);
  HOI_CHECK(static_cast<int64_t>(n) == pred.shape[0], what, ": ", n, " per-sample values for ", pred.shape[0],
            " samples");
}

}  // namespace

Schedule Schedule::cosine(int64_t steps) {
  HOI_CHECK(steps >= 1, "diffusion schedule: steps must be >= 1, got ", steps);
  Schedule s;
  const double T = static_cast<double>(steps);
  double ab = 1.0;
  for (int64_t i = 0; i < steps; ++i) {
    const double beta =
        std::min(1.0 - cosine_alpha_bar(static_cast<double>(i + 1) / T) / cosine_alpha_bar(i / T), kMaxBeta);
    ab *= 1.0 - beta;
    s.betas_.push_back(beta);
    s.alpha_bar_.push_back(ab);
    s.sqrt_ab_.push_back(std::sqrt(ab));
    s.sqrt_1mab_.push_back(std::sqrt(1.0 - ab));
  }
  return s;
}

double Schedule::alpha_bar_at(int64_t t) const {
  HOI_CHECK(t >= -1 && t < steps(), "diffusion schedule: timestep ", t, " outside [-1, ", steps(), ")");
  return t < 0 ? 1.0 : alpha_bar_[t];
}

template <class T>
void Schedule::q_sample(View<T> x_t, CView<T> x0, int64_t t, CView<T> eps) const {
  HOI_CHECK(t >= 0 && t < steps(), "q_sample: timestep ", t, " outside [0, ", steps(), ")");
  nn::check_shape(x_t.shape, x0.shape, "q_sample x_t");
  nn::check_shape(eps.shape, x0.shape, "q_sample eps");
  const T a = T(sqrt_ab_[t]), b = T(sqrt_1mab_[t]);
  for (int64_t i = 0; i < x0.numel(); ++i) x_t.data[i] = a * x0.data[i] + b * eps.data[i];
}

template <class T>
void x0_loss(std::span<double> loss, CView<T> pred, CView<T> target) {
  check_loss_args(loss.size(), pred, target, "x0 loss");
  const int64_t B = pred.shape[0], n = pred.numel() / std::max<int64_t>(B, 1);
  for (int64_t b = 0; b < B; ++b) {
    double sum = 0;
    for (int64_t i = b * n; i < (b + 1) * n; ++i) {
      const double e = double(pred.data[i]) - double(target.data[i]);
      sum += e * e;
    }
    loss[b] = sum / static_cast<double>(n);
  }
}

template <class T>
void x0_loss_backward(View<T> d_pred, CView<T> pred, CView<T> target, std::span<const double> d_loss) {
  check_loss_args(d_loss.size(), pred, target, "x0 loss backward");
  nn::check_shape(d_pred.shape, pred.shape, "x0 loss backward d_pred");
  const int64_t B = pred.shape[0], n = pred.numel() / std::max<int64_t>(B, 1);
  for (int64_t b = 0; b < B; ++b) {
    const T k = T(2.0 * d_loss[b] / static_cast<double>(n));
    for (int64_t i = b * n; i < (b + 1) * n; ++i) d_pred.data[i] = k * (pred.data[i] - target.data[i]);
  }
}

#define HOI_INSTANTIATE(T)                                                         \
  template void Schedule::q_sample<T>(View<T>, CView<T>, int64_t, CView<T>) const; \
  template void x0_loss<T>(std::span<double>, CView<T>, CView<T>);                 \
  template void x0_loss_backward<T>(View<T>, CView<T>, CView<T>, std::span<const double>);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::diffusion
