#include "body/ik.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "body/skeleton.h"
#include "nn/check.h"

namespace hoidini::body {

namespace {

using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using M3 = Eigen::Matrix3d;
using RowMat = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

Vector3d ev(const Vec3& v) {
  return {v[0], v[1], v[2]};
}
Vec3 av(const Vector3d& v) {
  return {v.x(), v.y(), v.z()};
}
M3 em(const Mat3& r) {
  return Eigen::Map<const RowMat>(r.data());
}
Mat3 am(const M3& m) {
  Mat3 r;
  Eigen::Map<RowMat>(r.data()) = m;
  return r;
}
// Columns x, y, x cross y (x, y orthonormal).
M3 frame(const Vector3d& x, const Vector3d& y) {
  M3 f;
  f.col(0) = x;
  f.col(1) = y;
  f.col(2) = x.cross(y);
  return f;
}
// A unit vector perpendicular to n (preferring the part of `want` that is).
Vector3d perpendicular(const Vector3d& n, const Vector3d& want, const Vector3d& fallback) {
  Vector3d p = want - want.dot(n) * n;
  if (p.norm() < 1e-6) p = fallback - fallback.dot(n) * n;
  return p.normalized();
}
// The angle of q's twist about the unit axis a (swing-twist decomposition), in (-pi, pi].
double twist_angle(const M3& r, const Vector3d& a) {
  const Quaterniond q(r);
  return 2 * std::atan2(q.vec().dot(a), q.w());
}

// The wrist ahead of the elbow ahead of the shoulder at rest: arm bone vectors and the elbow's hinge.
struct ArmRest {
  Vector3d upper, fore, hinge;
};
ArmRest arm_rest(const BodyModel& m, const ArmJoints& aj) {
  ArmRest r;
  r.upper = ev(rest_joint(m, aj.elbow)) - ev(rest_joint(m, aj.shoulder));
  r.fore = ev(rest_joint(m, aj.wrist)) - ev(rest_joint(m, aj.elbow));
  // The elbow bends the forearm toward the front of the T-pose.
  r.hinge = r.upper.cross(Vector3d::UnitY()).normalized();
  return r;
}

}  // namespace

Mat3 hand_orientation(Side side, const Vec3& palm, const Vec3& fingers) {
  const Vector3d p = ev(palm).normalized();
  const Vector3d f = perpendicular(p, ev(fingers), Vector3d::UnitY());
  const Vector3d f0(side == Side::Right ? 1 : -1, 0, 0), p0(0, 0, -1);
  return am(frame(f, p) * frame(f0, p0).transpose());
}

ArmResult solve_arm(const BodyModel& model, Pose& pose, Side side, const ArmTarget& t) {
  const ArmJoints aj = arm_joints(side);
  const ArmRest rest = arm_rest(model, aj);
  const Vector3d target = ev(t.wrist);
  if (t.collar > 0) {
    // Protraction: the collar turns the shoulder part of the way toward the target, from its rest
    // (so that solving again for the same target gives the same pose).
    pose.set_rotation(aj.collar, kIdentity3);
    const WorldPose w = world_pose(model, pose);
    const Vector3d c = ev(w.joint(aj.collar));
    const AngleAxisd turn(Quaterniond::FromTwoVectors(ev(w.joint(aj.shoulder)) - c, target - c));
    const M3 d = AngleAxisd(std::min(turn.angle() * t.collar, t.max_collar), turn.axis()).toRotationMatrix();
    const M3 gp = em(w.rotation(kParents[aj.collar])), gc = em(w.rotation(aj.collar));
    pose.set_rotation(aj.collar, am(gp.transpose() * d * gc));
  }
  const WorldPose w = world_pose(model, pose);
  const Vector3d s = ev(w.joint(aj.shoulder));
  const M3 g_parent = em(w.rotation(kParents[aj.shoulder]));

  // |upper + R(hinge, theta) fore|^2 = a^2 + b^2 + 2 a c cos(theta + psi0), c the forearm's part
  // across the hinge and psi0 its rest angle from the upper arm.
  const double a = rest.upper.norm(), b = rest.fore.norm();
  const Vector3d fore_across = rest.fore - rest.hinge.dot(rest.fore) * rest.hinge;
  const double c = fore_across.norm();
  const double psi0 = std::atan2(rest.hinge.dot(rest.upper.cross(fore_across)), rest.upper.dot(fore_across));
  const Vector3d to_target = target - s;
  const double d = to_target.norm();
  const double cos_needed = (d * d - a * a - b * b) / (2 * a * c);
  const double wanted = std::acos(std::clamp(cos_needed, -1.0, 1.0)) - psi0;
  ArmResult result;
  result.reachable = std::abs(cos_needed) <= 1 && wanted >= 0 && wanted <= t.max_elbow_flexion;
  const double theta = std::clamp(wanted, 0.0, t.max_elbow_flexion);
  const double reach = std::sqrt(std::max(0.0, a * a + b * b + 2 * a * c * std::cos(theta + psi0)));

  // The elbow on the circle about the shoulder->target axis, placed by the swivel.
  const Vector3d n = d > 1e-9 ? Vector3d(to_target / d) : Vector3d::UnitY();
  const Vector3d m0 = perpendicular(n, -Vector3d::UnitZ(), -Vector3d::UnitY());
  const Vector3d m1 = (side == Side::Right ? -1.0 : 1.0) * n.cross(m0);
  const Vector3d m = std::cos(t.swivel) * m0 + std::sin(t.swivel) * m1;
  const double cos_alpha = std::clamp((a * a + reach * reach - b * b) / (2 * a * reach), -1.0, 1.0);
  const Vector3d upper_dir = cos_alpha * n + std::sqrt(1 - cos_alpha * cos_alpha) * m;
  // The forearm bends away from the elbow's side: that fixes the hinge axis in the world.
  const Vector3d hinge_world = upper_dir.cross(-perpendicular(upper_dir, m, n)).normalized();
  const M3 g_shoulder =
      frame(upper_dir, hinge_world) * frame(rest.upper.normalized(), rest.hinge).transpose();
  pose.set_rotation(aj.shoulder, am(g_parent.transpose() * g_shoulder));

  // Hinge flexion at the elbow; the forearm's twist shared between the elbow and the wrist.
  const M3 flex = AngleAxisd(theta, rest.hinge).toRotationMatrix();
  const M3 wrist_needed = (g_shoulder * flex).transpose() * em(t.hand);
  const Vector3d fore_axis = rest.fore.normalized();
  const M3 elbow_twist =
      AngleAxisd(t.elbow_twist_share * twist_angle(wrist_needed, fore_axis), fore_axis).toRotationMatrix();
  pose.set_rotation(aj.elbow, am(flex * elbow_twist));
  pose.set_rotation(aj.wrist, am(elbow_twist.transpose() * wrist_needed));

  const WorldPose done = world_pose(model, pose);
  result.position_error = (ev(done.joint(aj.wrist)) - target).norm();
  result.orientation_error = rotation_distance(done.rotation(aj.wrist), t.hand);
  result.elbow_flexion = theta;
  return result;
}

void hinge_hips(const BodyModel& model, Pose& pose, double angle) {
  const M3 old_root = em(pose.rotation(0));
  const M3 new_root = old_root * AngleAxisd(angle, -Vector3d::UnitX()).toRotationMatrix();
  pose.set_rotation(0, am(new_root));
  Vector3d mid_offset = Vector3d::Zero();
  for (int hip : {1, 2}) {
    pose.set_rotation(hip, am(new_root.transpose() * old_root * em(pose.rotation(hip))));
    mid_offset += 0.5 * (ev(rest_joint(model, hip)) - ev(rest_joint(model, 0)));
  }
  // The hips differ only along the pelvis' own x axis, which the hinge keeps: both stay in place.
  pose.root = av(ev(pose.root) + (old_root - new_root) * mid_offset);
}

void crouch(const BodyModel& model, Pose& pose, double drop, double back) {
  const WorldPose w = world_pose(model, pose);
  const M3 pelvis = em(w.rotation(0));
  Vector3d ahead(pelvis(0, 1), pelvis(1, 1), 0);
  ahead.normalize();
  const Vector3d shift = -back * ahead - drop * Vector3d::UnitZ();
  pose.root = av(ev(pose.root) + shift);
  for (int s : {0, 1}) {  // left, right: the hip, knee and ankle joints are 1 + s, 4 + s, 7 + s
    const int hip = 1 + s, knee = 4 + s, ankle = 7 + s;
    const Vector3d hip_at = ev(w.joint(hip)) + shift, knee_was = ev(w.joint(knee)),
                   ankle_at = ev(w.joint(ankle));
    const double thigh = (ev(rest_joint(model, knee)) - ev(rest_joint(model, hip))).norm();
    const double shin = (ev(rest_joint(model, ankle)) - ev(rest_joint(model, knee))).norm();
    const double d = (ankle_at - hip_at).norm();
    HOI_CHECK(d < thigh + shin && d > std::abs(thigh - shin), "crouch: a drop of ", drop, " m and ", back,
              " m back put a hip out of its leg's reach");
    // The knee where the thigh and the shin meet, forward of the hip-ankle line (law of cosines).
    const Vector3d down = (ankle_at - hip_at) / d;
    const Vector3d forward = perpendicular(down, ahead, Vector3d::UnitY());
    const double cos_hip = std::clamp((thigh * thigh + d * d - shin * shin) / (2 * thigh * d), -1.0, 1.0);
    const Vector3d knee_at = hip_at + thigh * (cos_hip * down + std::sqrt(1 - cos_hip * cos_hip) * forward);
    // Each bone turned by the least rotation onto its new direction; the foot keeps its world rotation.
    const M3 hip_was = em(w.rotation(hip)), knee_rot_was = em(w.rotation(knee));
    const M3 hip_now =
        Quaterniond::FromTwoVectors(knee_was - (hip_at - shift), knee_at - hip_at).toRotationMatrix() *
        hip_was;
    const M3 knee_carried = hip_now * hip_was.transpose() * knee_rot_was;
    const Vector3d shin_carried = knee_carried * (ev(rest_joint(model, ankle)) - ev(rest_joint(model, knee)));
    const M3 knee_now =
        Quaterniond::FromTwoVectors(shin_carried, ankle_at - knee_at).toRotationMatrix() * knee_carried;
    pose.set_rotation(hip, am(pelvis.transpose() * hip_now));
    pose.set_rotation(knee, am(hip_now.transpose() * knee_now));
    pose.set_rotation(ankle, am(knee_now.transpose() * em(w.rotation(ankle))));
  }
}

void bend_spine(Pose& pose, const Vec3& rotation) {
  const Vector3d r = ev(rotation);
  const double angle = r.norm();
  const Vector3d axis = angle > 0 ? Vector3d(r / angle) : Vector3d::UnitZ();
  constexpr int kJointsOfSpine[3] = {kSpine1, kSpine2, kSpine3};
  constexpr double kShare[3] = {0.3, 0.35, 0.35};
  // Rotations about one axis compose to the whole: each joint's frame keeps the axis where it was.
  for (int i = 0; i < 3; ++i)
    pose.set_rotation(kJointsOfSpine[i], am(AngleAxisd(kShare[i] * angle, axis).toRotationMatrix()));
}

Vec3 lean_spine(const BodyModel& model, Pose& pose, const Vec3& target, double bend, double twist_share) {
  const WorldPose w = world_pose(model, pose);
  const Vector3d local = em(w.rotation(0)).transpose() * (ev(target) - ev(w.joint(kSpine1)));
  Vector3d ahead(local.x(), local.y(), 0);
  ahead = ahead.norm() > 1e-9 ? Vector3d(ahead.normalized()) : Vector3d::UnitY();
  const double bearing = std::atan2(-local.x(), local.y());
  const M3 twist = AngleAxisd(twist_share * bearing, Vector3d::UnitZ()).toRotationMatrix();
  const M3 lean = AngleAxisd(bend, Vector3d::UnitZ().cross(ahead)).toRotationMatrix();
  const Vec3 rotation = rotation_vector(am(lean * twist));
  bend_spine(pose, rotation);
  return rotation;
}

Vec3 gaze_direction(const WorldPose& world) {
  return mat_vec(world.rotation(kHead), {0, 1, 0});
}

Vec3 eye_point(const WorldPose& world) {
  const Vector3d p = ev(world.joint(kHead)) + em(world.rotation(kHead)) * Vector3d(0, 0.075, 0.065);
  return av(p);
}

double look_at(const BodyModel& model, Pose& pose, const Vec3& target, double neck_share, double max_angle) {
  double budget = max_angle;
  // A second pass corrects for the eyes moving with the neck's share of the turn.
  for (int pass = 0; pass < 2; ++pass) {
    const WorldPose w = world_pose(model, pose);
    const Vector3d gaze = ev(gaze_direction(w)), want = (ev(target) - ev(eye_point(w))).normalized();
    const AngleAxisd turn(Quaterniond::FromTwoVectors(gaze, want));
    const double angle = std::min(turn.angle(), budget);
    budget -= angle;
    const M3 g_neck = AngleAxisd(neck_share * angle, turn.axis()) * em(w.rotation(kNeck));
    const M3 g_head = AngleAxisd(angle, turn.axis()) * em(w.rotation(kHead));
    pose.set_rotation(kNeck, am(em(w.rotation(kParents[kNeck])).transpose() * g_neck));
    pose.set_rotation(kHead, am(g_neck.transpose() * g_head));
  }
  const WorldPose w = world_pose(model, pose);
  const Vector3d want = (ev(target) - ev(eye_point(w))).normalized();
  return std::acos(std::clamp(ev(gaze_direction(w)).dot(want), -1.0, 1.0));
}

}  // namespace hoidini::body
