#include "support/gradcheck.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace hoidini::test {

double dot(nn::CView<double> r, nn::CView<double> y) {
  double s = 0;
  for (int64_t i = 0; i < y.numel(); ++i) s += r.data[i] * y.data[i];
  return s;
}

void fill_normal(nn::View<double> v, nn::Rng& rng, double scale) {
  for (auto& x : v) x = scale * rng.normal();
}
void fill_normal(nn::View<float> v, nn::Rng& rng, double scale) {
  for (auto& x : v) x = static_cast<float>(scale * rng.normal());
}

std::string check_gradients(const std::function<double()>& loss, const std::vector<GradInput>& inputs,
                            const GradCheckOptions& opt) {
  std::ostringstream report;
  int failures = 0;
  nn::Rng rng(opt.seed);
  auto note = [&](const std::string& what, double analytic, double numeric) {
    if (std::abs(analytic - numeric) <= opt.atol + opt.rtol * std::abs(numeric)) return;
    if (++failures <= 10) report << what << ": analytic " << analytic << " numeric " << numeric << "\n";
  };

  for (const auto& in : inputs) {
    const int64_t n = in.value.numel();
    std::vector<int64_t> idx;
    if (n <= opt.full_check_limit) {
      for (int64_t i = 0; i < n; ++i) idx.push_back(i);
    } else {
      for (int k = 0; k < opt.sampled_indices; ++k) idx.push_back(rng.uniform_int(n));
    }
    for (int64_t i : idx) {
      double& x = in.value.data[i];
      const double x0 = x, h = opt.step * std::max(1.0, std::abs(x0));
      x = x0 + h;
      const double lp = loss();
      x = x0 - h;
      const double lm = loss();
      x = x0;
      note(in.name + "[" + std::to_string(i) + "]", in.grad.data[i], (lp - lm) / (2 * h));
    }
  }

  // Directional checks over all inputs at once: (L(x + h u) - L(x - h u)) / 2h vs <g, u>.
  for (int d = 0; d < opt.directions; ++d) {
    std::vector<std::vector<double>> u(inputs.size()), saved(inputs.size());
    double expected = 0, norm2 = 0;
    for (size_t k = 0; k < inputs.size(); ++k) {
      const auto& in = inputs[k];
      u[k].resize(in.value.numel());
      saved[k].assign(in.value.begin(), in.value.end());
      for (size_t i = 0; i < u[k].size(); ++i) {
        u[k][i] = rng.normal();
        norm2 += u[k][i] * u[k][i];
      }
    }
    const double inv = 1.0 / std::sqrt(std::max(norm2, 1e-300));
    for (size_t k = 0; k < inputs.size(); ++k)
      for (size_t i = 0; i < u[k].size(); ++i) {
        u[k][i] *= inv;
        expected += inputs[k].grad.data[i] * u[k][i];
      }
    auto shift = [&](double s) {
      for (size_t k = 0; k < inputs.size(); ++k)
        for (size_t i = 0; i < u[k].size(); ++i) inputs[k].value.data[i] = saved[k][i] + s * u[k][i];
    };
    const double h = opt.step;
    shift(h);
    const double lp = loss();
    shift(-h);
    const double lm = loss();
    shift(0);
    note("direction " + std::to_string(d), expected, (lp - lm) / (2 * h));
  }
  if (failures > 10) report << "... " << failures << " failures in all\n";
  return report.str();
}

}  // namespace hoidini::test
