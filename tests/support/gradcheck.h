// Finite-difference gradient checks in double.
//
// The loss under test is L = sum(R * y) for a fixed random cotangent R (never sum(y), which is
// constant for softmax or LayerNorm and hides wrong formulas). Each input is checked element by
// element when small, at random indices when large, and along random joint directions.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "nn/rng.h"
#include "nn/tensor.h"

namespace hoidini::test {

struct GradInput {
  std::string name;
  nn::View<double> value;       // perturbed in place (restored afterwards)
  nn::View<const double> grad;  // the analytic gradient of the loss with respect to value
};

struct GradCheckOptions {
  double step = 1e-6;  // relative: h = step * max(1, |x|)
  double atol = 1e-6;  // pass if |analytic - numeric| <= atol + rtol * |numeric|
  double rtol = 1e-5;
  int64_t full_check_limit = 2000;  // inputs up to this size are checked at every element
  int sampled_indices = 64;
  int directions = 3;
  uint64_t seed = 1;
};

// Returns "" when every check passes, else a report of the first failures.
std::string check_gradients(const std::function<double()>& loss, const std::vector<GradInput>& inputs,
                            const GradCheckOptions& opt = {});

// sum(r * y)
double dot(nn::CView<double> r, nn::CView<double> y);

void fill_normal(nn::View<double> v, nn::Rng& rng, double scale = 1.0);
void fill_normal(nn::View<float> v, nn::Rng& rng, double scale = 1.0);

}  // namespace hoidini::test
