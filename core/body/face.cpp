#include "body/face.h"

#include <cmath>

#include "body/kinematics.h"
#include "body/skeleton.h"
#include "nn/check.h"

namespace hoidini::body {

std::optional<std::array<double, 3>> find_rest_mouth_point(const BodyModel& m) {
  const float* head = m.rest_joints.data() + 3 * kHead;
  std::optional<std::array<double, 3>> mouth;
  for (int64_t v = 0; v < m.num_vertices(); ++v) {
    const float* p = m.rest_vertices.data() + 3 * v;
    if (std::abs(p[0] - head[0]) > 0.02 || p[2] < head[2] - 0.03 || p[2] > head[2] + 0.01) continue;
    if (dominant_joint(m, v) != kHead || (mouth && p[1] <= (*mouth)[1])) continue;
    mouth = std::array<double, 3>{p[0], p[1], p[2]};
  }
  return mouth;
}

std::array<double, 3> rest_mouth_point(const BodyModel& m) {
  const std::optional<std::array<double, 3>> mouth = find_rest_mouth_point(m);
  HOI_CHECK(mouth.has_value(), m.name,
            ": no head vertex near the midline at the head joint's height (no mouth point)");
  return *mouth;
}

std::array<double, 3> posed_on_joint(const BodyModel& m, int j, const std::array<double, 3>& rest, const float* joints,
                                     const float* global_rot) {
  return pose_on_bone(rest, joints + 3 * j, global_rot + 9 * j, m.rest_joints.data() + 3 * j);
}

}  // namespace hoidini::body
