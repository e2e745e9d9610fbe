#include "eval/adherence.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "body/skeleton.h"

namespace hoidini::eval {

namespace {
constexpr int64_t J = body::kJoints;
}  // namespace

Adherence prompt_adherence(const Trajectory& d, const geometry::Mesh& mesh) {
  Adherence a;
  a.head_distance_m = std::numeric_limits<double>::infinity();
  const geometry::Bounds box = geometry::bounds(mesh);
  const geometry::Vec3d c = box.center();
  double start_low = 0, left = 0, right = 0;
  int64_t lifted = 0;
  for (int64_t f = 0; f < d.frames; ++f) {
    const float* r = d.object_rot + f * 9;
    const float* t = d.object_trans + f * 3;
    const float* head = d.joints + (f * J + body::kHead) * 3;
    double low = std::numeric_limits<double>::infinity();
    for (int64_t v = 0; v < mesh.num_vertices(); ++v) {
      const float* p = mesh.vertex(v);
      double w[3];
      for (int k = 0; k < 3; ++k) w[k] = r[3 * k] * p[0] + r[3 * k + 1] * p[1] + r[3 * k + 2] * p[2] + t[k];
      a.head_distance_m = std::min(a.head_distance_m, std::hypot(w[0] - head[0], w[1] - head[1], w[2] - head[2]));
      low = std::min(low, w[2]);
    }
    a.max_tilt_deg = std::max(a.max_tilt_deg, std::acos(std::clamp(double(r[8]), -1.0, 1.0)) * 180 / M_PI);
    if (f == 0) start_low = low;
    if (low > start_low + 0.03) {
      double centre[3];
      for (int k = 0; k < 3; ++k) centre[k] = r[3 * k] * c[0] + r[3 * k + 1] * c[1] + r[3 * k + 2] * c[2] + t[k];
      const float* lw = d.joints + (f * J + body::kLeftWrist) * 3;
      const float* rw = d.joints + (f * J + body::kRightWrist) * 3;
      left += std::hypot(lw[0] - centre[0], lw[1] - centre[1], lw[2] - centre[2]);
      right += std::hypot(rw[0] - centre[0], rw[1] - centre[1], rw[2] - centre[2]);
      ++lifted;
    }
  }
  if (lifted) a.carrying_hand = left < right ? "left" : "right";
  return a;
}

double motion_distance(const Trajectory& a, const Trajectory& b, int64_t first) {
  double sum = 0;
  int64_t n = 0;
  for (int64_t f = first; f < a.frames; ++f)
    for (int64_t j = 0; j < J; ++j, ++n) {
      const float* p = a.joints + (f * J + j) * 3;
      const float* q = b.joints + (f * J + j) * 3;
      sum += std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
    }
  return n ? sum / double(n) : 0.0;
}

}  // namespace hoidini::eval
