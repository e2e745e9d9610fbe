// The cosine schedule against the values of spec 6.1, forward noising, and the x0 loss with its
// gradient (central differences in double).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "diffusion/schedule.h"
#include "diffusion/x0_loss.h"
#include "nn/rng.h"
#include "support/errors.h"

namespace hoidini::test {
namespace {

TEST(Schedule, CosineMatchesTheReferenceForEightSteps) {
  const diffusion::Schedule s = diffusion::Schedule::cosine(8);
  const double betas[8] = {0.04220, 0.11567, 0.19219, 0.27825, 0.38362, 0.52604, 0.74027, 0.99900};
  const double abar[8] = {0.957805, 0.847012, 0.684227, 0.493844, 0.304395, 0.144272, 0.037472, 3.7e-5};
  ASSERT_EQ(s.steps(), 8);
  for (int i = 0; i < 8; ++i) {
    EXPECT_NEAR(s.betas()[i], betas[i], 1e-5) << i;
    EXPECT_NEAR(s.alphas_cumprod()[i], abar[i], std::max(1e-6, 1e-4 * abar[i])) << i;
  }
  EXPECT_TRUE(contains(error_of([] { diffusion::Schedule::cosine(0); }), "at least 1"));
}

TEST(Schedule, QSampleMixesSignalAndNoise) {
  const diffusion::Schedule s = diffusion::Schedule::cosine(8);
  const std::vector<double> x0 = {1, -2, 0.5}, eps = {0.3, 0.1, -1};
  std::vector<double> xt(3);
  s.q_sample<double>({xt.data(), {3}}, {x0.data(), {3}}, 5, {eps.data(), {3}});
  const double a = s.alphas_cumprod()[5];
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(xt[i], std::sqrt(a) * x0[i] + std::sqrt(1 - a) * eps[i]);
  EXPECT_TRUE(contains(error_of([&] {
                         s.q_sample<double>({xt.data(), {3}}, {x0.data(), {3}}, 8, {eps.data(), {3}});
                       }),
                       "outside [0, 8)"));
}

TEST(X0Loss, PerSampleMeanAndGradient) {
  const int64_t B = 3, P = 4, D = 5, n = B * P * D;
  nn::Rng rng(2);
  std::vector<double> pred(n), target(n), d(n);
  for (auto& v : pred) v = rng.normal();
  for (auto& v : target) v = rng.normal();
  const nn::Shape shape{B, P, D};
  std::vector<double> loss(B);
  diffusion::x0_loss<double>(loss, {pred.data(), shape}, {target.data(), shape});
  for (int64_t b = 0; b < B; ++b) {
    double sum = 0;
    for (int64_t i = b * P * D; i < (b + 1) * P * D; ++i)
      sum += (pred[i] - target[i]) * (pred[i] - target[i]);
    EXPECT_NEAR(loss[b], sum / (P * D), 1e-12);
  }
  // A weighted sum of the per-sample losses, differentiated numerically.
  const std::vector<double> w = {0.5, -1.0, 2.0};
  diffusion::x0_loss_backward<double>({d.data(), shape}, {pred.data(), shape}, {target.data(), shape}, w);
  auto total = [&] {
    std::vector<double> l(B);
    diffusion::x0_loss<double>(l, {pred.data(), shape}, {target.data(), shape});
    return w[0] * l[0] + w[1] * l[1] + w[2] * l[2];
  };
  for (int64_t i = 0; i < n; i += 7) {
    const double keep = pred[i], h = 1e-6;
    pred[i] = keep + h;
    const double up = total();
    pred[i] = keep - h;
    const double down = total();
    pred[i] = keep;
    EXPECT_NEAR(d[i], (up - down) / (2 * h), 1e-7) << i;
  }
  EXPECT_TRUE(contains(error_of([&] {
                         std::vector<double> l(2);
                         diffusion::x0_loss<double>(l, {pred.data(), shape}, {target.data(), shape});
                       }),
                       "2 loss values"));
}

}  // namespace
}  // namespace hoidini::test
