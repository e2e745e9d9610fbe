// Procedural human-object interactions for the embedded profile's training data: the built-in body
// takes a library object from a randomised table and does one of eight actions with it, built from
// the inverse kinematics and grasp closing of body/ik.h and body/grasp.h and the reach and grasp
// plans of data/reach.h (shared with the demo). docs/synthetic_data.md describes the phases, the
// randomisation and the limits.
//
// Phases: stand, reach, grasp (the open hand comes in, the fingers close), the action's own
// manipulation (a chain of object key poses the holding hand follows), release, retreat and return
// to standing. The object rests exactly on the table top whenever no hand holds it and rides rigidly
// on the holding hand's wrist otherwise; the hips hinge about the hip joints, so the feet stay
// planted.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "body/body_model.h"
#include "body/grasp.h"
#include "body/pose.h"
#include "geometry/mesh.h"
#include "geometry/table.h"

namespace hoidini::data {

enum class Action { Lift, Pass, Drink, Inspect, Pour, Shake, Place, Carry };
inline constexpr std::array<Action, 8> kActions = {Action::Lift,    Action::Pass, Action::Drink,
                                                   Action::Inspect, Action::Pour, Action::Shake,
                                                   Action::Place,   Action::Carry};
const char* action_name(Action a);
// Throws Error listing the names when `name` is none of them.
Action parse_action(const std::string& name);

// The action x object matrix (docs/synthetic_data.md): whether the generator makes `action` with the
// library object `object` (pour needs something that holds liquid or grains, carry a large object, ...).
bool action_fits(Action action, const std::string& object);

struct SynthOptions {
  Action action = Action::Lift;
  uint64_t seed = 0;
  double fps = 20;
  int64_t min_frames = 0;  // standing frames pad the end up to this count
  // The grasping hand (the giving hand of a pass; ignored by the two-handed carry); drawn when unset.
  std::optional<body::Side> side;
  // How far the knees bend as the body leans to the table: a share of the full crouch (data/reach.cpp,
  // about 23 degrees at full lean), times a per-sequence draw in [0.4, 1.6] (1: the embedded model's
  // training data); 0: straight legs, the sequence as before the option existed.
  double knees = 1;
};

struct SynthMotion {
  Action action = Action::Lift;
  double fps = 20;
  body::Side side = body::Side::Right;  // the (first) grasping hand
  std::string hand;                     // "left", "right" or "both" (pass and carry)
  geometry::Table table = geometry::Table::canonical();
  std::vector<body::Pose> poses;         // one per frame
  std::vector<body::ObjectPose> object;  // one per frame, v_world = R v_mesh + t
  // Per frame and hand (left, right): the hand is closing on, holding or letting go of the object;
  // contacts are only looked for in these frames.
  std::vector<std::array<uint8_t, 2>> engaged;
  std::vector<uint8_t> held;  // per frame: a hand carries the object (it is not at rest on the table)
  double reach_error = 0;     // the largest arm IK residual of a hand on the resting object (m)
  double grasp_penetration = 0;  // the deepest hand vertex inside the object after grasp closing (m)
  int min_grasp_contacts = 0;    // the fewest anchors touching after a grasp closing, over the grasps

  int64_t frames() const { return static_cast<int64_t>(poses.size()); }
};

// One sequence of `options.action` with the object (its mesh file's frame: base at z = 0, centred in
// x and y, as the library's objects are), every random choice drawn from options.seed, so the same
// options give the same motion. Throws Error when no valid scene was found for the object.
SynthMotion make_synth_motion(const body::BodyModel& model, const geometry::Mesh& object, const std::string& name,
                              const SynthOptions& options);

// A prompt naming the action, the object and the hand(s), one of at least three phrasings per action.
std::string synth_prompt(Action action, const std::string& object, body::Side side, uint64_t phrasing);

}  // namespace hoidini::data
