// Inverse kinematics on the built-in body (body/ik.h), checked with the library's forward kinematics:
// reachable wrist targets are met within 1 mm with the hand turned as asked, the swivel moves the
// elbow, unreachable targets are reported and reached toward, the hip hinge and the crouch keep the
// feet where they are, the spine leans and the head looks where asked.
#include <gtest/gtest.h>

#include <cmath>

#include "body/builtin_body.h"
#include "body/ik.h"
#include "support/assets.h"

namespace hoidini::test {
namespace {

using namespace body;
using geometry::Vec3d;

const BodyModel& builtin() {
  static const BodyModel& m = test::builtin_body();
  return m;
}

double dist(const Vec3& a, const Vec3& b) {
  return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}
Vec3 add(const Vec3& a, const Vec3& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
Vec3 unit(Vec3 v) {
  const double n = std::hypot(v[0], v[1], v[2]);
  return {v[0] / n, v[1] / n, v[2] / n};
}
double angle(const Vec3& a, const Vec3& b) {
  const Vec3 u = unit(a), v = unit(b);
  return std::acos(std::clamp(u[0] * v[0] + u[1] * v[1] + u[2] * v[2], -1.0, 1.0));
}
Vec3 sided(Side s, Vec3 v) {
  if (s == Side::Left) v[0] = -v[0];
  return v;
}
constexpr double kDeg = M_PI / 180;

TEST(HandOrientation, TurnsTheRestHandOntoThePalmAndFingerDirections) {
  for (Side s : {Side::Left, Side::Right}) {
    EXPECT_LT(rotation_distance(hand_orientation(s, {0, 0, -1}, sided(s, {1, 0, 0})), kIdentity3), 1e-12)
        << "the rest hand";
    const Vec3 palm = unit({-0.3, 0, 0.2}), want{0.1, 1, 0.3};
    const Mat3 r = hand_orientation(s, palm, want);
    EXPECT_LT(angle(mat_vec(r, {0, 0, -1}), palm), 1e-9) << "palm";
    // The fingers along the part of the wanted direction across the palm.
    const double along = want[0] * palm[0] + want[1] * palm[1] + want[2] * palm[2];
    const Vec3 across{want[0] - along * palm[0], want[1] - along * palm[1], want[2] - along * palm[2]};
    EXPECT_LT(angle(mat_vec(r, sided(s, {1, 0, 0})), across), 1e-9);
  }
}

TEST(ArmIk, ReachesReachableTargetsWithTheHandTurnedAsAsked) {
  const BodyModel& m = builtin();
  int solved = 0;
  for (Side s : {Side::Left, Side::Right}) {
    const Vec3 shoulder = world_pose(m, rest_pose(m)).joint(arm_joints(s).shoulder);
    const Mat3 hands[3] = {hand_orientation(s, {0, 0, -1}, {0, 1, 0}),            // palm down, fingers ahead
                           hand_orientation(s, sided(s, {-1, 0, 0}), {0, 1, 0}),  // handshake
                           hand_orientation(s, sided(s, {-1, 0.3, 0}), {0, 0.3, -1})};  // reaching down
    for (const Vec3& dir : {Vec3{0.1, 1, 0}, Vec3{0.3, 0.8, -0.6}, Vec3{-0.4, 0.7, -0.3}, Vec3{0.2, 0.3, -1},
                            Vec3{0.5, 0.6, 0.4}})
      for (double reach : {0.34, 0.42, 0.49})
        for (const Mat3& hand : hands)
          for (double swivel : {0.0, 0.5}) {
            const Vec3 d = unit(sided(s, dir));
            ArmTarget t;
            t.wrist = add(shoulder, {reach * d[0], reach * d[1], reach * d[2]});
            t.hand = hand;
            t.swivel = swivel;
            Pose p = rest_pose(m);
            const ArmResult r = solve_arm(m, p, s, t);
            const WorldPose w = world_pose(m, p);
            EXPECT_TRUE(r.reachable);
            EXPECT_LT(dist(w.joint(arm_joints(s).wrist), t.wrist), 1e-3)
                << side_name(s) << " reach " << reach;
            EXPECT_LT(rotation_distance(w.rotation(arm_joints(s).wrist), hand), 2 * kDeg);
            EXPECT_LT(r.position_error, 1e-3);
            EXPECT_LE(r.elbow_flexion, t.max_elbow_flexion);
            // The elbow bends about its hinge only: the upper arm and forearm make the flexion's angle.
            const Vec3 e = w.joint(arm_joints(s).elbow), sh = w.joint(arm_joints(s).shoulder);
            const Vec3 upper = {e[0] - sh[0], e[1] - sh[1], e[2] - sh[2]};
            const Vec3 wr = w.joint(arm_joints(s).wrist);
            const Vec3 fore = {wr[0] - e[0], wr[1] - e[1], wr[2] - e[2]};
            EXPECT_NEAR(angle(upper, fore), r.elbow_flexion, 2 * kDeg);
            ++solved;
          }
  }
  EXPECT_EQ(solved, 2 * 5 * 3 * 3 * 2);
}

TEST(ArmIk, SwivelTurnsTheElbowOutwardAboutTheShoulderWristAxis) {
  const BodyModel& m = builtin();
  for (Side s : {Side::Left, Side::Right}) {
    const ArmJoints aj = arm_joints(s);
    ArmTarget t;
    t.wrist = sided(s, {0.25, 0.3, 1.1});
    t.hand = hand_orientation(s, sided(s, {-1, 0, 0}), {0, 1, 0});
    Vec3 elbow[3];
    const double swivels[3] = {-0.6, 0.0, 0.6};
    for (int k = 0; k < 3; ++k) {
      Pose p = rest_pose(m);
      t.swivel = swivels[k];
      solve_arm(m, p, s, t);
      const WorldPose w = world_pose(m, p);
      EXPECT_LT(dist(w.joint(aj.wrist), t.wrist), 1e-3);
      elbow[k] = w.joint(aj.elbow);
    }
    EXPECT_GT(dist(elbow[0], elbow[2]), 0.08) << "the swivel moves the elbow";
    EXPECT_LT(elbow[1][2], std::min(elbow[0][2], elbow[2][2])) << "swivel 0 is the lowest elbow";
    const double out = s == Side::Right ? 1 : -1;
    EXPECT_GT(out * elbow[2][0], out * elbow[1][0] + 0.02) << "positive swivel is outward";
    EXPECT_LT(out * elbow[0][0], out * elbow[1][0] - 0.02);
  }
}

TEST(ArmIk, UnreachableTargetsAreReportedAndReachedToward) {
  const BodyModel& m = builtin();
  for (Side s : {Side::Left, Side::Right}) {
    const ArmJoints aj = arm_joints(s);
    const Vec3 shoulder = world_pose(m, rest_pose(m)).joint(aj.shoulder);
    ArmTarget far;
    far.wrist = add(shoulder, {0, 1.0, -0.2});
    far.hand = hand_orientation(s, {0, 0, -1}, {0, 1, 0});
    Pose p = rest_pose(m);
    const ArmResult r = solve_arm(m, p, s, far);
    const WorldPose w = world_pose(m, p);
    EXPECT_FALSE(r.reachable);
    EXPECT_NEAR(r.position_error, dist(w.joint(aj.wrist), far.wrist), 1e-9) << "the residual is reported";
    EXPECT_GT(r.position_error, 0.45);
    const Vec3 wrist = w.joint(aj.wrist);
    EXPECT_LT(angle({wrist[0] - shoulder[0], wrist[1] - shoulder[1], wrist[2] - shoulder[2]},
                    {far.wrist[0] - shoulder[0], far.wrist[1] - shoulder[1], far.wrist[2] - shoulder[2]}),
              1.5 * kDeg)
        << "the arm points at the target";
    EXPECT_LT(r.elbow_flexion, 0.05) << "straight";
    EXPECT_LT(rotation_distance(w.rotation(aj.wrist), far.hand), 2 * kDeg)
        << "the hand still turned as asked";
    // Too close: the elbow would have to fold past its limit.
    ArmTarget near = far;
    near.wrist = add(shoulder, {0, 0.05, -0.03});
    Pose q = rest_pose(m);
    const ArmResult rn = solve_arm(m, q, s, near);
    EXPECT_FALSE(rn.reachable);
    EXPECT_NEAR(rn.elbow_flexion, near.max_elbow_flexion, 1e-9);
    EXPECT_GT(rn.position_error, 0.05);
  }
}

TEST(ArmIk, SolvingAgainGivesTheSamePose) {
  const BodyModel& m = builtin();
  ArmTarget t;
  t.wrist = {0.3, 0.3, 1.1};
  t.hand = hand_orientation(Side::Right, {-1, 0, 0}, {0, 1, -0.3});
  t.swivel = 0.4;
  t.collar = 0.3;
  Pose p = rest_pose(m);
  solve_arm(m, p, Side::Right, t);
  const Pose once = p;
  const ArmResult again = solve_arm(m, p, Side::Right, t);
  EXPECT_LT(again.position_error, 1e-3);
  for (int i = 0; i < kJoints * 9; ++i) EXPECT_NEAR(p.local[i], once.local[i], 1e-12) << i;
  EXPECT_GT(rotation_distance(p.rotation(arm_joints(Side::Right).collar), kIdentity3), 0.05)
      << "the collar helps";
}

TEST(HipHinge, LeansForwardWithTheFeetPlanted) {
  const BodyModel& m = builtin();
  const WorldPose before = world_pose(m, rest_pose(m));
  Pose p = rest_pose(m);
  hinge_hips(m, p, 0.5);
  const WorldPose after = world_pose(m, p);
  for (int j : {1, 2, 4, 5, 7, 8, kLeftFoot, kRightFoot})
    EXPECT_LT(dist(before.joint(j), after.joint(j)), 1e-9) << kJointNames[j];
  EXPECT_GT(after.joint(kHead)[1], before.joint(kHead)[1] + 0.25) << "the head goes forward";
  EXPECT_LT(after.joint(kHead)[2], before.joint(kHead)[2] - 0.05) << "and down";
  EXPECT_NEAR(rotation_distance(p.rotation(0), kIdentity3), 0.5, 1e-9);
}

// The angle between the thigh (hip to knee) and the shin (knee to ankle), as eval/plausibility reads it.
double knee_flexion(const WorldPose& w, int s) {
  const Vec3 h = w.joint(1 + s), k = w.joint(4 + s), a = w.joint(7 + s);
  return angle({k[0] - h[0], k[1] - h[1], k[2] - h[2]}, {a[0] - k[0], a[1] - k[1], a[2] - k[2]});
}

TEST(Crouch, BendsTheKneesForwardWithTheFeetPlantedAndFlat) {
  const BodyModel& m = builtin();
  // A pose with the body turned and the legs apart, so that nothing rests on the rest pose's axes.
  Pose p = rest_pose(m);
  p.set_rotation(0, axis_angle_matrix({0, 0, 1}, 0.4));
  p.set_rotation(1, axis_angle_matrix({0, 1, 0}, -0.08));
  p.set_rotation(2, axis_angle_matrix({0, 1, 0}, 0.08));
  const WorldPose before = world_pose(m, p);
  const Vec3 root = p.root;
  crouch(m, p, 0.04, 0.03);
  const WorldPose after = world_pose(m, p);
  for (int j : {7, 8, kLeftFoot, kRightFoot})
    EXPECT_LT(dist(before.joint(j), after.joint(j)), 1e-7) << kJointNames[j];
  for (int j : {7, 8, kLeftFoot, kRightFoot})
    EXPECT_LT(rotation_distance(before.rotation(j), after.rotation(j)), 1e-6)
        << kJointNames[j] << " stays flat";
  EXPECT_LT(rotation_distance(before.rotation(0), after.rotation(0)), 1e-6)
      << "the pelvis keeps its rotation";
  // The pelvis went down 4 cm and 3 cm back along its own forward axis (rotated 0.4 rad about z).
  const Vec3 ahead{-std::sin(0.4), std::cos(0.4), 0};
  EXPECT_NEAR(p.root[2], root[2] - 0.04, 1e-12);
  EXPECT_NEAR((p.root[0] - root[0]) * ahead[0] + (p.root[1] - root[1]) * ahead[1], -0.03, 1e-12);
  for (int s : {0, 1}) {
    const double bend = knee_flexion(after, s) - knee_flexion(before, s);
    EXPECT_GT(bend, 25 * kDeg) << "the knees bend";
    const Vec3 k = after.joint(4 + s), a = after.joint(7 + s);
    EXPECT_GT((k[0] - a[0]) * ahead[0] + (k[1] - a[1]) * ahead[1], 0.05) << "forward, over the feet";
  }
  // Bone lengths are the skeleton's: forward kinematics rotates, it never stretches.
  EXPECT_THROW(crouch(m, p, -0.3, 0), std::exception) << "a hip out of its leg's reach";
}

TEST(SpineLean, BendsTheChestTowardTheTarget) {
  const BodyModel& m = builtin();
  const WorldPose before = world_pose(m, rest_pose(m));
  Pose p = rest_pose(m);
  const Vec3 target{0.3, 0.5, 0.8};
  const Vec3 r = lean_spine(m, p, target, 0.4, 0.5);
  const WorldPose after = world_pose(m, p);
  // The three spine joints compose to the returned rotation.
  const Mat3 chest = mul(mul(p.rotation(3), p.rotation(6)), p.rotation(9));
  EXPECT_LT(rotation_distance(chest, axis_angle_matrix(r, std::hypot(r[0], r[1], r[2]))), 1e-6);
  const Vec3 nb = before.joint(12), na = after.joint(12);
  EXPECT_GT(na[1] - nb[1], 0.05) << "the neck moves forward";
  EXPECT_GT(na[0] - nb[0], 0.01) << "and toward the target's side";
  EXPECT_LT(na[2], nb[2]);
  // Facing: half the bearing of the target (atan2(0.3, 0.5)) turns the chest toward +x.
  const Vec3 chest_forward = mat_vec(after.rotation(9), {0, 1, 0});
  EXPECT_GT(chest_forward[0], 0.1);
  for (int j : {1, 2, kLeftFoot, kRightFoot}) EXPECT_LT(dist(before.joint(j), after.joint(j)), 1e-12);
}

TEST(LookAt, TurnsTheGazeOntoThePoint) {
  const BodyModel& m = builtin();
  for (const Vec3& target : {Vec3{0.4, 0.6, 1.2}, Vec3{-0.5, 0.8, 1.7}, Vec3{0.1, 0.5, 0.9}}) {
    Pose p = rest_pose(m);
    const double left = look_at(m, p, target);
    const WorldPose w = world_pose(m, p);
    const Vec3 eye = eye_point(w);
    const double off = angle(gaze_direction(w), {target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]});
    EXPECT_LT(off, 2 * kDeg);
    EXPECT_NEAR(left, off, 1e-9);
    EXPECT_GT(rotation_distance(p.rotation(12), kIdentity3), 0.05) << "the neck takes a share";
  }
  // Behind the body: the turn stops at its limit and says how far is left.
  Pose p = rest_pose(m);
  const double left = look_at(m, p, {0, -1, 1.6}, 0.4, 0.8);
  EXPECT_GT(left, M_PI - 0.8 - 0.2);
}

}  // namespace
}  // namespace hoidini::test
