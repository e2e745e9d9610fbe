// The scripted motions' shared pieces (the demo, data/demo_motion.h, and the synthetic generator,
// data/synth_motion.h): the standing body, a hand reaching on soft knees with the hips hinged and the
// spine leant, and the plan of how an open hand meets an object and closes on it.
//
// The body stands at the origin facing +y (body_model.h); a right-hand quantity is mirrored through
// x = 0 for the left hand.
#pragma once

#include <functional>
#include <vector>

#include "body/body_model.h"
#include "body/grasp.h"
#include "body/ik.h"
#include "body/pose.h"
#include "geometry/mesh.h"
#include "geometry/scene.h"

namespace hoidini::data {

using body::Mat3;
using body::Pose;
using body::Side;
using body::Vec3;

// Quintic smoothstep: zero velocity and acceleration at both ends.
double ease(double u);
// A right-side rotation turned into the left side's (mirrored through x = 0), and a vector.
Mat3 mirrored(const Mat3& r);
Vec3 sided(Side side, Vec3 v);
Side other(Side side);

extern const body::HandShape kRelaxedHand, kOpenHand;

// Standing with the arms hanging, elbows and fingers relaxed.
Pose standing_pose(const body::BodyModel& model);
// Copies the fifteen finger joints of `side`.
void copy_hand(Pose& to, const Pose& from, Side side);

// A side's arm on wrist targets, the body leaning as far as the target needs.
struct Reach {
  const body::BodyModel* model = nullptr;
  Side side = Side::Right;
  Pose standing;
  Mat3 free_arm{};  // the other shoulder's world rotation when standing
  double arm_length = 0;
  double chest_height = 0;  // spine3's height when standing (crouch_for)
  // Applied to the spine after the lean (body sway; identity when null), at the time of the pose.
  std::function<Mat3(double time)> sway;
  // How far the knees bend as the body leans to a low target: the share of the full crouch (0:
  // straight legs, the default; data/synth_motion.h SynthOptions::knees).
  double knees = 0;

  Reach(const body::BodyModel& model, Side side, const Pose& standing);

  body::ArmTarget target(const Vec3& wrist, const Mat3& hand) const;
  // The share of the full crouch for a hand on `wrist`: `knees` for a target at the table, less as it
  // rises, none from the chest up (one drinks and looks standing straight).
  double crouch_for(const Vec3& wrist) const;
  // Standing on knees bent by crouch x lean of the full crouch, with the hips hinged by `lean` of its
  // maximum, the feet planted: the pelvis, legs and root of a leaning pose.
  Pose legs(double lean, double crouch) const;
  // legs(lean, crouch) with the spine bent toward `look` by `lean` (0..1 of their maxima)
  // and swayed for `time`; when swing_free_arm, the other arm hangs, swung back a little, clear of
  // the table's edge.
  Pose leaning(double lean, const Vec3& look, double time = 0, bool swing_free_arm = true,
               double crouch = 0) const;
  // Puts this side's wrist on the target and copies the hand of `fingers`; returns the IK residual (m).
  // The elbow bends at most max_elbow_flexion (ArmTarget's default unless given).
  double place_hand(Pose& p, const Vec3& wrist, const Mat3& hand, const Pose& fingers,
                    double max_elbow_flexion = body::ArmTarget{}.max_elbow_flexion) const;
  // Leaning, the arm on the wrist target, the eyes on `look`, the hand shaped as in `fingers`;
  // the residual is folded into *error (max) when given.
  Pose at(const Vec3& wrist, const Mat3& hand, double lean, const Vec3& look, const Pose& fingers,
          double* error, double time = 0) const;
  // The least lean that brings the shoulder within a comfortable reach of the wrist target (crouched
  // by crouch_for(wrist)).
  double lean_for(const Vec3& wrist, const Vec3& look) const;
  // Joint-wise blend of two poses with the legs of legs(lean_now, crouch_now), redone exactly so the
  // feet stay planted (a blended root would drift by a millimetre).
  Pose blend(const Pose& a, const Pose& b, double u, double lean_now, double crouch_now = 0) const;
};

// How one hand takes an object at a given pose: from the side, palm toward the object's axis, thumb
// up; or from above, palm down, when the object is too low to be held by its side.
struct GraspPlanOptions {
  // Where the palm meets the object's side, as an azimuth for the right hand (mirrored for the left):
  // 0 is the object's +x side, 90 degrees its far side.
  double contact_azimuth = 0.349;  // 20 degrees
  double lean = -1;                // the body's lean at the grasp; < 0: the least that reaches
  double time = 0;                 // the sway's time at the grasp
  bool swing_free_arm = true;
  const geometry::Scene* obstacle = nullptr;  // stops the fingers (the table); may be null
  // The lowest height the open hand keeps above `base` (the table top; ignored when the object is
  // off the table, base = -inf).
  double base = -1e9;
};

struct GraspPlan {
  Side side = Side::Right;
  bool top_grasp = false;
  Vec3 palm{};   // the palm's normal, the direction the open hand moves in
  Mat3 hand{};   // the wrist's world rotation
  Vec3 look{};   // where the eyes rest during the grasp
  Vec3 wrist_pre{}, wrist_grasp{};  // before the approach, and touching
  Vec3 pre_offset{};               // wrist_pre - the approach's start: back off along it
  double lean = 0;
  double reach_error = 0;  // the arm IK's residual at the grasp (m)
  Pose open, closed;  // the whole body at the grasp, hand open / closed on the object
  body::GraspResult grasp;
  // The object in the wrist's frame while held: object = wrist * held.
  Mat3 held_rot{};
  Vec3 held_pos{};

  // The object's pose when the hand's wrist has world pose (rotation, joint).
  body::ObjectPose object_at(const Mat3& wrist_rot, const Vec3& wrist) const;
};

// Plans the grasp of `object` (the mesh in its file's frame, and its scene) resting or held at
// `pose`, by `reach`'s hand. Throws Error when the object has no usable cross-section.
GraspPlan plan_grasp(const Reach& reach, const geometry::Mesh& object, const geometry::Scene& object_scene,
                     const body::ObjectPose& pose, const GraspPlanOptions& options);

// The direction (azimuth) in which a part sticks out of the object, e.g. a mug's handle: from the
// surface's area centroid to the middle of the bounding box, when they are more than 8 mm apart.
// NaN for an object without one.
double protrusion_azimuth(const geometry::Mesh& m);

// The yaw that turns a protrusion (a handle) away from `side`'s hand, between its finger tips and
// thumb, plus `extra` (radians).
double yaw_away_from_hand(const geometry::Mesh& m, Side side, double extra);

}  // namespace hoidini::data
