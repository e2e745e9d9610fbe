#include "dno/decorrelation.h"

#include <vector>

namespace hoidini::dno {

template <class T>
double decorrelation(CView<T> z, nn::Rng& pad_rng, View<T> grad, double scale) {
  HOI_CHECK(z.shape.rank == 2 && z.shape[0] >= 2, "decorrelation: z must be [L >= 2, C], got ", z.shape.str());
  const int64_t L = z.shape[0], C = z.shape[1];
  if (!grad.empty()) nn::check_shape(grad.shape, z.shape, "decorrelation gradient");
  int64_t len = 1;
  while (len < L) len *= 2;
  // Level 0 in double: the padded z; every further level is the pair average of the one before.
  std::vector<std::vector<double>> level(1, std::vector<double>(len * C));
  for (int64_t i = 0; i < L * C; ++i) level[0][i] = static_cast<double>(z.data[i]);
  for (int64_t i = L * C; i < len * C; ++i) level[0][i] = pad_rng.normal();
  std::vector<double> mean_products;  // S of each level
  for (int64_t n = len;; n /= 2) {
    const std::vector<double>& x = level.back();
    double s = 0;
    for (int64_t t = 0; t < n; ++t) {
      const double* a = x.data() + t * C;
      const double* b = x.data() + ((t + n - 1) % n) * C;
      for (int64_t c = 0; c < C; ++c) s += a[c] * b[c];
    }
    mean_products.push_back(s / static_cast<double>(n * C));
    if (n <= 2) break;
    std::vector<double> pooled((n / 2) * C);
    for (int64_t t = 0; t < n / 2; ++t)
      for (int64_t c = 0; c < C; ++c) pooled[t * C + c] = 0.5 * (x[2 * t * C + c] + x[(2 * t + 1) * C + c]);
    level.push_back(std::move(pooled));
  }
  double r = 0;
  for (double s : mean_products) r += s * s;
  if (grad.empty()) return r;

  // Backward from the coarsest level: d term / d x[t] = 2 S (x[t - 1] + x[t + 1]) / (n C), then
  // each pooled entry hands half of its gradient to both of its parents.
  std::vector<double> up;
  for (size_t k = level.size(); k-- > 0;) {
    const std::vector<double>& x = level[k];
    const int64_t n = static_cast<int64_t>(x.size()) / C;
    std::vector<double> d(n * C, 0.0);
    if (!up.empty())
      for (int64_t t = 0; t < n; ++t)
        for (int64_t c = 0; c < C; ++c) d[t * C + c] = 0.5 * up[(t / 2) * C + c];
    const double w = 2.0 * mean_products[k] / static_cast<double>(n * C);
    for (int64_t t = 0; t < n; ++t) {
      const double* prev = x.data() + ((t + n - 1) % n) * C;
      const double* next = x.data() + ((t + 1) % n) * C;
      for (int64_t c = 0; c < C; ++c) d[t * C + c] += w * (prev[c] + next[c]);
    }
    up = std::move(d);
  }
  for (int64_t i = 0; i < L * C; ++i) grad.data[i] += static_cast<T>(scale * up[i]);
  return r;
}

template double decorrelation<float>(CView<float>, nn::Rng&, View<float>, double);
template double decorrelation<double>(CView<double>, nn::Rng&, View<double>, double);

}  // namespace hoidini::dno
