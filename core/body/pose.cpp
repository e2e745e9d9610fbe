#include "body/pose.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "body/kinematics.h"
#include "body/mat3.h"
#include "body/rotations.h"
#include "nn/arena.h"

namespace hoidini::body {

namespace {

using RowMat = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

Eigen::Quaterniond to_quat(const Mat3& r) {
  return Eigen::Quaterniond(Eigen::Map<const RowMat>(r.data()).eval()).normalized();
}
Mat3 from_quat(const Eigen::Quaterniond& q) {
  Mat3 r;
  Eigen::Map<RowMat>(r.data()) = q.normalized().toRotationMatrix();
  return r;
}

}  // namespace

Mat3 mul(const Mat3& a, const Mat3& b) {
  Mat3 c;
  mat3_mul(c.data(), a.data(), b.data());
  return c;
}

Mat3 transpose(const Mat3& a) {
  return {a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]};
}

Vec3 mat_vec(const Mat3& r, const Vec3& v) {
  Vec3 y;
  mat3_vec(y.data(), r.data(), v.data());
  return y;
}

Mat3 axis_angle_matrix(const Vec3& axis, double angle) {
  const double n = std::hypot(axis[0], axis[1], axis[2]);
  HOI_CHECK(n > 0, "axis_angle_matrix: zero axis");
  const double aa[3] = {axis[0] * angle / n, axis[1] * angle / n, axis[2] * angle / n};
  Mat3 r;
  axis_angle_to_matrix<double>(r.data(), aa);
  return r;
}

Vec3 rotation_vector(const Mat3& r) {
  Vec3 aa;
  matrix_to_axis_angle<double>(aa.data(), r.data());
  return aa;
}

double rotation_distance(const Mat3& a, const Mat3& b) {
  const Vec3 d = rotation_vector(mul(transpose(a), b));
  return std::hypot(d[0], d[1], d[2]);
}

Mat3 slerp(const Mat3& a, const Mat3& b, double t) {
  return from_quat(to_quat(a).slerp(t, to_quat(b)));
}

ArmJoints arm_joints(Side side) {
  return side == Side::Left ? ArmJoints{13, 16, 18, 20} : ArmJoints{14, 17, 19, 21};
}

const char* side_name(Side side) {
  return side == Side::Left ? "left" : "right";
}

Part hand_part(Side side) {
  return side == Side::Left ? Part::LeftHand : Part::RightHand;
}

Vec3 rest_joint(const BodyModel& model, int joint) {
  return {model.rest_joints[3 * joint], model.rest_joints[3 * joint + 1], model.rest_joints[3 * joint + 2]};
}

Mat3 Pose::rotation(int joint) const {
  Mat3 r;
  std::copy_n(local.begin() + 9 * joint, 9, r.begin());
  return r;
}

void Pose::set_rotation(int joint, const Mat3& r) {
  std::copy(r.begin(), r.end(), local.begin() + 9 * joint);
}

Pose rest_pose(const BodyModel& model) {
  Pose p;
  for (int j = 0; j < kJoints; ++j) p.set_rotation(j, kIdentity3);
  p.root = {model.rest_joints[0], model.rest_joints[1], model.rest_joints[2]};
  return p;
}

Pose interpolate(const Pose& a, const Pose& b, double t) {
  Pose p;
  for (int j = 0; j < kJoints; ++j) p.set_rotation(j, slerp(a.rotation(j), b.rotation(j), t));
  for (int c = 0; c < 3; ++c) p.root[c] = (1 - t) * a.root[c] + t * b.root[c];
  return p;
}

Mat3 WorldPose::rotation(int j) const {
  Mat3 r;
  std::copy_n(global.begin() + 9 * j, 9, r.begin());
  return r;
}

WorldPose world_pose(const BodyModel& model, const Pose& pose) {
  WorldPose w;
  forward_kinematics<double>(nn::View<double>(w.global.data(), {1, kJoints, 3, 3}),
                             nn::View<double>(w.joints.data(), {1, kJoints, 3}),
                             nn::CView<double>(pose.local.data(), {1, kJoints, 3, 3}),
                             nn::CView<double>(pose.root.data(), {1, 3}),
                             nn::CView<float>(model.rest_joints.data(), {kJoints, 3}));
  return w;
}

std::vector<Vec3> skin_vertices(const SkinSet& set, const WorldPose& world) {
  std::vector<Vec3> out(static_cast<size_t>(set.size()));
  // A hand's vertices need a few kB; the arena's first block is sized for that, not the 64 MB default.
  nn::Arena arena(size_t{1} << 16);
  skin_forward<double>(nn::View<double>(out.data()->data(), {1, set.size(), 3}), {}, set,
                       nn::CView<double>(world.global.data(), {1, kJoints, 3, 3}),
                       nn::CView<double>(world.joints.data(), {1, kJoints, 3}), {}, arena);
  return out;
}

}  // namespace hoidini::body
