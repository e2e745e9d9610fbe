// One pose of a body as the kinematic tools (ik.h, grasp.h) edit it: local rotation matrices [52, 3, 3]
// and the root translation (the pelvis world position), in double, with the world transforms and
// skinned vertices of that pose from the library's forward kinematics and linear blend skinning.
// Rotations are row-major 3x3 acting on column vectors (v' = R v), as everywhere in body/.
#pragma once

#include <array>
#include <vector>

#include "body/body_model.h"
#include "body/skinning.h"
#include "geometry/vec.h"

namespace hoidini::body {

using Vec3 = geometry::Vec3d;
using Mat3 = std::array<double, 9>;

inline constexpr Mat3 kIdentity3 = {1, 0, 0, 0, 1, 0, 0, 0, 1};

// Thin wrappers of mat3.h and rotations.h on arrays.
Mat3 mul(const Mat3& a, const Mat3& b);
Mat3 transpose(const Mat3& a);
Vec3 mat_vec(const Mat3& r, const Vec3& v);
// Rotation by `angle` radians about `axis` (any non-zero length).
Mat3 axis_angle_matrix(const Vec3& axis, double angle);
// axis * angle, angle in [0, pi].
Vec3 rotation_vector(const Mat3& r);
// The angle of a^T b (radians).
double rotation_distance(const Mat3& a, const Mat3& b);
// Spherical interpolation, t in [0, 1].
Mat3 slerp(const Mat3& a, const Mat3& b, double t);

enum class Side { Left = 0, Right = 1 };
struct ArmJoints {
  int collar, shoulder, elbow, wrist;
};
ArmJoints arm_joints(Side side);
const char* side_name(Side side);
Part hand_part(Side side);
// A joint's position in the rest pose.
Vec3 rest_joint(const BodyModel& model, int joint);

struct Pose {
  std::array<double, kJoints * 9> local{};  // [52, 3, 3]
  Vec3 root{};                              // pelvis world position

  Mat3 rotation(int joint) const;
  void set_rotation(int joint, const Mat3& r);
};

// All local rotations identity, the pelvis where the model's rest pose has it.
Pose rest_pose(const BodyModel& model);
// Joint-wise slerp of the rotations and a lerp of the root, t in [0, 1].
Pose interpolate(const Pose& a, const Pose& b, double t);

// World rotations and positions of every joint of a pose (forward_kinematics of kinematics.h).
struct WorldPose {
  std::array<double, kJoints * 9> global{};
  std::array<double, kJoints * 3> joints{};

  Vec3 joint(int j) const { return {joints[3 * j], joints[3 * j + 1], joints[3 * j + 2]}; }
  Mat3 rotation(int j) const;
};
WorldPose world_pose(const BodyModel& model, const Pose& pose);

// World positions of a vertex set in a pose (skin_forward of skinning.h, no pose blend shapes).
std::vector<Vec3> skin_vertices(const SkinSet& set, const WorldPose& world);

}  // namespace hoidini::body
