#include "body/pose.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "body/kinematics.h"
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
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      c[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
  return c;
}

Mat3 transpose(const Mat3& a) {
  return {a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]};
}

Vec3 mat_vec(const Mat3& r, const Vec3& v) {
  return {r[0] * v[0] + r[1] * v[1] + r[2] * v[2], r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
          r[6] * v[0] + r[7] * v[1] + r[8] * v[2]};
}

Mat3 axis_angle_matrix(const Vec3& axis, double angle) {
  const Eigen::Vector3d a(axis[0], axis[1], axis[2]);
  HOI_CHECK(a.norm() > 0, "axis_angle_matrix: zero axis");
  return from_quat(Eigen::Quaterniond(Eigen::AngleAxisd(angle, a.normalized())));
}

Vec3 rotation_vector(const Mat3& r) {
  Eigen::Quaterniond q = to_quat(r);
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Eigen::AngleAxisd aa(q);
  const Eigen::Vector3d v = aa.angle() * aa.axis();
  return {v.x(), v.y(), v.z()};
}

double rotation_distance(const Mat3& a, const Mat3& b) {
  const Mat3 d = mul(transpose(a), b);
  return std::acos(std::clamp(0.5 * (d[0] + d[4] + d[8] - 1.0), -1.0, 1.0));
}

Mat3 rotation_between(const Vec3& from, const Vec3& to) {
  const Eigen::Vector3d f(from[0], from[1], from[2]), t(to[0], to[1], to[2]);
  HOI_CHECK(f.norm() > 0 && t.norm() > 0, "rotation_between: zero vector");
  return from_quat(Eigen::Quaterniond::FromTwoVectors(f, t));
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
