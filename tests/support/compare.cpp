#include "support/compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace hoidini::test {

std::string Diff::str() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "rel %.3g (max|diff| %.3g / max|ref| %.3g), nmse %.3g", rel, max_abs,
                max_ref, nmse);
  return buf;
}

template <class A, class B>
Diff diff(const A* ours, const B* ref, int64_t n) {
  Diff d;
  double se = 0, sr = 0;
  for (int64_t i = 0; i < n; ++i) {
    const double a = static_cast<double>(ours[i]), b = static_cast<double>(ref[i]);
    // A non-finite value on either side is a failure, not something max() may skip.
    const double e = std::isfinite(a) && std::isfinite(b) ? std::abs(a - b) : INFINITY;
    d.max_abs = std::max(d.max_abs, e);
    d.max_ref = std::max(d.max_ref, std::abs(b));
    se += (a - b) * (a - b);
    sr += b * b;
  }
  d.rel = d.max_ref > 0 ? d.max_abs / d.max_ref : d.max_abs;
  d.nmse = sr > 0 ? se / sr : se;
  return d;
}

template Diff diff<float, float>(const float*, const float*, int64_t);
template Diff diff<double, double>(const double*, const double*, int64_t);
template Diff diff<float, double>(const float*, const double*, int64_t);

}  // namespace hoidini::test
