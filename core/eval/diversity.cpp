#include "eval/diversity.h"

#include <cmath>

#include "body/skeleton.h"

namespace hoidini::eval {

double motion_distance(const float* a, const float* b, int64_t frames, int64_t first) {
  constexpr int64_t J = body::kJoints;
  double sum = 0;
  int64_t n = 0;
  for (int64_t f = first; f < frames; ++f)
    for (int64_t j = 0; j < J; ++j, ++n) {
      const float* p = a + (f * J + j) * 3;
      const float* q = b + (f * J + j) * 3;
      sum += std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
    }
  return n ? sum / double(n) : 0.0;
}

}  // namespace hoidini::eval
