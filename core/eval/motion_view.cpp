#include "eval/motion_view.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "body/skeleton.h"
#include "nn/check.h"

namespace hoidini::eval {

bool MotionView::touches(int64_t f, int h) const {
  const std::array<bool, 2>& c = (*per_frame)[f].hand_contact;
  return h < 0 ? c[0] || c[1] : c[h];
}

std::array<double, 3> MotionView::object_point(int64_t f, const float* p) const {
  const float* r = object_rot + 9 * f;
  const float* t = object_trans + 3 * f;
  std::array<double, 3> w;
  for (int k = 0; k < 3; ++k) w[k] = double(r[3 * k]) * p[0] + double(r[3 * k + 1]) * p[1] + double(r[3 * k + 2]) * p[2] + t[k];
  return w;
}

double MotionView::object_low(int64_t f) const {
  const geometry::Mesh& mesh = object->mesh();
  double low = std::numeric_limits<double>::infinity();
  for (int64_t v = 0; v < mesh.num_vertices(); ++v) low = std::min(low, object_point(f, mesh.vertex(v))[2]);
  return low;
}

double MotionView::object_motion(int64_t a, int64_t b) const {
  const geometry::Mesh& mesh = object->mesh();
  double most = 0;
  for (int64_t v = 0; v < mesh.num_vertices(); ++v) {
    const auto p = object_point(a, mesh.vertex(v)), q = object_point(b, mesh.vertex(v));
    most = std::max(most, std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]));
  }
  return most;
}

PersonFrame person_frame(const MotionView& m) {
  HOI_CHECK(m.frames > 0, "checks: the motion has no frame");
  const float* r = m.global_rot;  // the pelvis at frame 0
  double fx = r[1], fy = r[4];    // R (0, 1, 0)
  const double n = std::hypot(fx, fy);
  HOI_CHECK(n > 1e-6, "checks: the pelvis faces straight up or down at the first frame");
  fx /= n, fy /= n;
  return {{fx, fy, 0}, {fy, -fx, 0}};
}

std::array<int64_t, 2> contact_span(const MotionView& m) {
  std::array<int64_t, 2> span{-1, -1};
  for (int64_t f = 0; f < m.frames; ++f)
    if (m.touches(f)) {
      if (span[0] < 0) span[0] = f;
      span[1] = f;
    }
  return span;
}

}  // namespace hoidini::eval
