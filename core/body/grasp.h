// Hand shapes and grasp closing on a Pose (pose.h): each finger curls about its segments' own
// flexion axes until it touches an object, the body's mesh posed by linear blend skinning and tested
// against the object with the closest-point and inside queries of geometry/scene.h.
//
// Fingers are numbered as the anchors are (thumb, index, middle, ring, pinky); each has three
// segments, proximal first. Angles are radians.
#pragma once

#include <array>
#include <vector>

#include "body/body_model.h"
#include "body/ik.h"
#include "body/pose.h"
#include "geometry/scene.h"

namespace hoidini::body {

inline constexpr int kFingers = 5;
enum Finger { kThumb = 0, kIndex, kMiddle, kRing, kPinky };
const char* finger_name(int finger);

// The three joints of a finger, proximal first.
std::array<int, 3> finger_joints(Side side, int finger);
// The finger's anchors (ids 0..59): the pads of segments 1, 2, 3 and the tip.
std::array<int, 4> finger_anchors(Side side, int finger);
// The palm's ten anchors.
std::array<int, 10> palm_anchors(Side side);

// Axes in each finger joint's own (rest) frame, found on the rest mesh.
struct HandAxes {
  // Per finger and segment: the unit axis whose positive rotation curls the segment toward its pad
  // (the bone direction crossed with the palm's normal; the thumb's pads' normal for the thumb). The
  // thumb's first segment closes by opposition instead: it turns about the axis from the pinky's side
  // of the palm to the index's crossed with the palm's normal, bringing the thumb in front of the palm.
  std::array<std::array<Vec3, 3>, kFingers> flexion{};
  // The thumb spreads away from the fingers about this one (the fingers' direction crossed with the
  // thumb's).
  Vec3 thumb_abduction{};
};
HandAxes hand_axes(const BodyModel& model, Side side);

// A hand shape, as rotations about HandAxes (0 everywhere = the rest hand, flat).
struct HandShape {
  std::array<double, 3> fingers{};  // flexion of segments 1..3 of the index, middle, ring and pinky
  std::array<double, 3> thumb{};    // opposition of the thumb's base, flexion of its segments 2, 3
  double thumb_abduction = 0;       // applied before the opposition, as a thumb spreads then turns
};
// Overwrites the fifteen finger joints of `side`.
void set_hand_shape(const BodyModel& model, Pose& pose, Side side, const HandShape& shape);

// Where an object is: v_world = rotation v_mesh + translation.
struct ObjectPose {
  Mat3 rotation = kIdentity3;
  Vec3 translation{};
  Vec3 to_world(const Vec3& v) const;
  Vec3 to_object(const Vec3& p) const;
};

struct GraspOptions {
  double touch_distance = 0.001;    // a segment touches when one of its vertices is this close (m)
  double contact_distance = 0.005;  // anchors this close to the surface are the grasp's contacts (m)
  double step = 0.05;               // flexion added per closing step (before bisection)
  std::array<double, 3> rates = {1.0, 1.0, 0.8};              // of the three segments
  std::array<double, 3> max_flexion = {1.55, 1.75, 1.4};      // added to the start shape, fingers
  std::array<double, 3> max_thumb_flexion = {1.4, 1.0, 1.2};  // and the thumb
  // Also stops fingers (e.g. the table), in world coordinates; may be null.
  const geometry::Scene* obstacle = nullptr;
};

struct GraspContacts {
  std::vector<int> anchors;         // anchor ids (0..59)
  std::vector<Vec3> object_points;  // the nearest surface point of each, in the object's frame
  std::vector<double> distances;    // signed distance of each (negative inside)
};

struct GraspResult {
  std::array<bool, kFingers> touching{};                  // the finger stopped on the object
  std::array<std::array<double, 3>, kFingers> flexion{};  // flexion added per segment
  GraspContacts contacts;
  double penetration = 0;  // depth of the deepest hand vertex inside the object (m, 0 when none)
};

// Closes the fingers of `side` from their current shape. Each finger closes on its own, its three
// segments advancing together (at `rates`); when a segment touches the object (or the obstacle), it
// and the segments proximal to it stop and the distal ones go on, until every segment is stopped or
// at its limit. A touch is found by bisection to within the tolerance, never inside the object.
GraspResult close_grasp(const BodyModel& model, Pose& pose, Side side, const geometry::Scene& object,
                        const ObjectPose& object_pose, const GraspOptions& options = {});

// The anchors of `side` within max_distance of the object's surface (or inside it) in a pose.
GraspContacts anchor_contacts(const BodyModel& model, const WorldPose& world, Side side,
                              const geometry::Scene& object, const ObjectPose& object_pose,
                              double max_distance);

// The smallest signed distance from the hand's vertices to the object (negative: inside).
double hand_clearance(const BodyModel& model, const WorldPose& world, Side side,
                      const geometry::Scene& object, const ObjectPose& object_pose);

struct Approach {
  ArmResult arm;         // of the last arm solve
  double clearance = 0;  // hand_clearance at the end (m)
  double travel = 0;     // how far the wrist moved (m)
};
// Moves the hand, shape and orientation kept, from target.wrist along `direction` by arm IK until its
// nearest vertex is `gap` from the object (sphere tracing: each move is the clearance left, so no
// vertex can pass into the object; a hand that starts closer backs out first), at most max_travel
// forward. target.wrist is left at the end point.
Approach approach_object(const BodyModel& model, Pose& pose, Side side, ArmTarget& target,
                         const Vec3& direction, const geometry::Scene& object, const ObjectPose& object_pose,
                         double gap, double max_travel);

}  // namespace hoidini::body
