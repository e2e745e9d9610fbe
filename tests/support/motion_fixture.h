// A random but plausible world motion for the representation tests, in double: smooth joint
// rotations on the real 52-joint tree (random rest joints), a tilted root whose heading turns through
// +-pi, a pelvis walking along that heading, joints from forward kinematics, a moving and turning
// object, random contact bits and contact points.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "body/skeleton.h"
#include "repr/features.h"

namespace hoidini::test {

struct MotionFixture {
  int64_t frames = 0;
  std::array<float, body::kJoints * 3> rest_joints{};
  std::vector<double> local_rot, trans, joints, object_rot, object_trans, contacts, local_points;
  // The root's Euler ZYX angles as generated: heading psi [F] (wrapped to [-pi, pi]), tilt (beta,
  // gamma) [F, 2].
  std::vector<double> heading, tilt;

  repr::Motion<const double> view() const;
};

MotionFixture random_motion(int64_t frames, uint64_t seed);

}  // namespace hoidini::test
