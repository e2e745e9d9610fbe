// Inverse kinematics on a Pose (pose.h): a two-bone arm with elbow swivel, a forward hinge at the
// hips and a crouch on bent knees that keep the feet planted, a spine lean and a head look-at.
// Shared by the demo animation, the synthetic data generator and start poses.
//
// The body is in its rest frame conventions (body_model.h): standing at the origin facing +y, z up,
// arms along -x (left) and +x (right) in the rest T-pose, palms down. Angles are radians.
#pragma once

#include "body/body_model.h"
#include "body/pose.h"

namespace hoidini::body {

// The world rotation of the wrist joint that puts the palm's normal along `palm` and the fingers along
// `fingers` (the component of `fingers` perpendicular to `palm` is used). At rest the palms face -z
// and the fingers point along -x (left) or +x (right).
Mat3 hand_orientation(Side side, const Vec3& palm, const Vec3& fingers);

struct ArmTarget {
  Vec3 wrist{};            // world position of the wrist joint
  Mat3 hand = kIdentity3;  // world rotation of the wrist joint (hand_orientation)
  // Elbow swivel about the shoulder->wrist axis: 0 puts the elbow as low as it goes, positive turns it
  // outward (away from the body's midline), on either side.
  double swivel = 0;
  // Fraction of the shoulder->target direction the collar turns the shoulder toward (0 = collar
  // untouched), at most max_collar.
  double collar = 0;
  double max_collar = 0.35;
  // Share of the forearm's twist (about its own axis) taken at the elbow; the wrist takes the rest,
  // so neither twists far enough to pinch the skin (linear blend skinning).
  double elbow_twist_share = 0.5;
  // The elbow bends about one hinge axis, from straight up to this flexion (the built-in body's skin
  // folds into itself beyond about 105 degrees).
  double max_elbow_flexion = 1.83;
};

struct ArmResult {
  bool reachable = false;        // the wrist target is within the arm's reach (straight .. max flexion)
  double position_error = 0;     // |wrist - target| after the solve (m): the residual when unreachable
  double orientation_error = 0;  // angle between the wrist's world rotation and the target's
  double elbow_flexion = 0;
};

// Sets the collar (when target.collar > 0, from its rest), shoulder, elbow and wrist local rotations of
// `side` so the wrist joint reaches target.wrist with world rotation target.hand. The rest of the pose
// (pelvis, spine) is kept and must be set first. An unreachable target is reached as far as the arm goes
// along the shoulder->target direction, and reported.
ArmResult solve_arm(const BodyModel& model, Pose& pose, Side side, const ArmTarget& target);

// Pitches the pelvis forward by `angle` about its own left-right axis; the hips are counter-rotated
// and the root moved so that both hip joints, and so the legs and feet, stay exactly where they were.
void hinge_hips(const BodyModel& model, Pose& pose, double angle);

// Lowers the pelvis by `drop` and moves it back by `back` (metres; back along the pelvis' forward
// axis seen from above), bending each leg's hip, knee and ankle in the plane of the hip, the ankle and
// that forward axis so that both ankle joints and the feet's world rotations stay exactly where they
// were: the knees bend forward, the feet stay planted and flat. The pelvis' rotation is kept. Throws
// when a hip would move out of its leg's reach (the leg straighter than straight).
void crouch(const BodyModel& model, Pose& pose, double drop, double back);

// Sets spine1, spine2, spine3 so that together they rotate the chest by `rotation` (axis * angle,
// in the pelvis frame), shared 30/35/35 % about the same axis.
void bend_spine(Pose& pose, const Vec3& rotation);

// Leans the chest toward `target`: a forward bend of `bend` in the direction of the target seen from
// above, after a twist about the pelvis' vertical axis of `twist_share` of the target's bearing
// (0 = no twist, 1 = the chest faces it). Returns the rotation given to bend_spine.
Vec3 lean_spine(const BodyModel& model, Pose& pose, const Vec3& target, double bend, double twist_share);

// Turns the neck and head so the face looks at `target`: the rotation from the current gaze to the
// target (at most max_angle), a share of it at the neck and the rest at the head. Returns the
// remaining angle between the gaze and the target direction.
double look_at(const BodyModel& model, Pose& pose, const Vec3& target, double neck_share = 0.4,
               double max_angle = 1.1);

// The face's forward direction (the head's rest +y) and the eye point (the head joint plus a rest
// offset) in a pose.
Vec3 gaze_direction(const WorldPose& world);
Vec3 eye_point(const WorldPose& world);

}  // namespace hoidini::body
