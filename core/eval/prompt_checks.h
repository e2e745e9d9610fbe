// Did the motion do what the prompt asked? Checked from the motion itself against labels a person
// wrote for the prompt (tests/data/prompt_set.json; never against the generator's own reading of the
// prompt). Every threshold is a field of PromptCheckLimits, documented in docs/eval.md ("Checks").
//   interaction   a hand touches the object (geometrically, metrics.h) and the object moves
//                 (some vertex min_travel or more);
//   lift          the object's lowest point rises lift_height above where it started;
//   drink         the object's rim (its top rim_fraction of height) comes within mouth_distance of
//                 the body's mouth point (body/face.h);
//   inspect       at some frame with the object lifted, the head faces it (the head's +y within
//                 gaze_angle of the direction to the object's centre) within inspect_distance;
//   pour          the object's up axis tilts past pour_tilt degrees;
//   shake         its centre, less its moving average over shake_window seconds, swings past
//                 shake_amplitude to alternate sides at least shake_swings times along one axis;
//   place         at the end it rests at table height moved place_distance or more, in the asked
//                 direction of the person's own frame when one is asked (the component along it is
//                 at least direction_share of the move), and within distance_tolerance of the
//                 asked distance; a place that later steps follow ("move it left, then put it
//                 back") is judged at its rest on the table on the way that moved it the most (at
//                 table height, still for still_seconds, a hand touching or not);
//   put_down      at the end it rests at table height and is still (every vertex within still_motion
//                 over the last still_seconds), no hand touching;
//   put_back      put_down, within back_distance of where it started;
//   pass          the hand that first holds it (the first to touch while lifted) is not the one
//                 that holds it last, and the last one holds it without the first;
//   carry         both hands touch in carry_share of the lifted frames, and it is moved as a
//                 place is;
//   order         with two or more timed steps (drink, inspect, pour, shake, pass) asked: each met
//                 (the frames its rule holds; a shake from its shake_swings-th swing, a pass while
//                 the second hand holds alone) at a frame no later than the last the next one is;
//   hand          the named hand touches in hold_share of the handled frames (lifted, or the object's
//                 centre moving at slide_speed or more: a slide is handled) and more than the other;
//                 both: each does; either: one does;
//   end           held: a hand touches at the last frame; on_table / at_start: put_down / put_back.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "eval/motion_view.h"

namespace hoidini::eval {

enum class StepKind { Lift, Place, Drink, Inspect, Pour, Shake, Pass, Carry, PutDown, PutBack };
enum class Direction { None, Left, Right, Away, Toward };
enum class HandLabel { Either, Left, Right, Both };
enum class EndLabel { Unspecified, Held, OnTable, AtStart };

struct AskedStep {
  StepKind kind = StepKind::Lift;
  Direction direction = Direction::None;   // place and carry
  std::optional<double> distance_m{};      // place and carry
};

struct PromptLabels {
  std::vector<AskedStep> steps;
  HandLabel hand = HandLabel::Either;
  EndLabel end = EndLabel::Unspecified;
};

// The names of the labels' JSON ("lift", "put_back", "left", "away", "at_start", ...); nullopt for
// another name.
const char* step_name(StepKind k);
std::optional<StepKind> find_step(const std::string& name);
std::optional<Direction> find_direction(const std::string& name);
std::optional<HandLabel> find_hand(const std::string& name);
std::optional<EndLabel> find_end(const std::string& name);
const char* hand_name(HandLabel h);
const char* end_name(EndLabel e);

struct PromptCheckLimits {
  double min_travel = 0.02;        // m, the interaction
  double lift_height = 0.05;       // m
  double rim_fraction = 0.15;      // of the object's height
  double mouth_distance = 0.04;    // m
  double gaze_angle = 25;          // degrees
  double inspect_distance = 0.6;   // m from the head
  double pour_tilt = 60;           // degrees
  double shake_window = 0.5;       // s
  double shake_amplitude = 0.01;   // m
  int shake_swings = 4;
  double place_distance = 0.05;    // m
  double direction_share = 0.7;
  double distance_tolerance = 0.5;  // of the asked distance, at least 5 cm
  double still_motion = 0.005;     // m
  double still_seconds = 0.5;
  double back_distance = 0.05;     // m
  double carry_share = 0.5, hold_share = 0.5;
  double slide_speed = 0.05;  // m/s of the object's centre: a handled frame on the table
};

struct CheckResult {
  std::string name;   // "interaction", "lift", "drink", ..., "hand", "end"
  bool passed = false;
  double value = 0;   // the measured figure the check compares (its unit in docs/eval.md)
};

struct PromptChecks {
  std::vector<CheckResult> checks;  // interaction first, then one per step, the order, the hand, the end
  bool passed() const;              // every check
};

PromptChecks prompt_checks(const MotionView& motion, const PromptLabels& labels, const PromptCheckLimits& limits = {});

// The interaction check alone: whether a hand touches the object and the object travels.
CheckResult interaction_check(const MotionView& motion, const PromptCheckLimits& limits = {});

}  // namespace hoidini::eval
