// The quality metrics of one generated motion (spec 14; the paper's appendix "Evaluation Metrics"):
// body-object penetration and floating (GRAB), contact distance to the targets, goal error, foot
// skate and jitter, and contact precision / recall / F1 against a reference contact sequence.
//
// Definitions (docs/decisions.md, "Losses and metrics"):
// - resting(f): the object's lowest vertex is within table_tolerance (5 mm) above the tabletop, or
//   below it, and inside the table's footprint: the object sits at table height. Other frames are
//   "lifted" (above table height).
// - depth(f): the largest penetration depth of the frame: over the body vertices inside the object,
//   their distance to the object's surface, and over the object vertices inside the body, their
//   distance to the body's surface (both ray-cast inside tests, geometry/scene.h). A frame
//   penetrates when some point is inside.
// - penetration (mm): the mean of depth(f) over the lifted frames that penetrate.
// - floating (mm): the mean over the lifted frames that do not penetrate of the shortest distance
//   from a body vertex to the object's surface.
// - contact distance (mm): the mean distance of the active anchors (contact > contact_threshold)
//   to their targets.
// - anchor-surface distance (mm): the mean unsigned distance of the same active anchors to the
//   object's surface: how close the hand is wherever the targets are (they may be refit to the
//   hand, dno/contact_refit.h).
// - goal error (cm): the mean over the goal frames of the object's translation error.
// - foot skate (cm, CHOIS's definition after NeMF): for the ankles (H = 8 cm) and the toe joints
//   left_foot / right_foot (H = 4 cm), heights above the floor (the toe joints' lowest z), the sum
//   over frames with height h < H of |xy_{f+1} - xy_f| (2 - 2^(h / H)), divided by the frame count;
//   the mean of the four joints.
// - jitter (m/s^3): the mean over windows and joints of the jerk magnitude |third difference| fps^3.
// - contact precision / recall / F1 over (frame, hand): the motion's hand touches the object when
//   one of its part vertices is within contact_distance (5 mm) of the object's surface or inside it;
//   the reference's when one of its 30 anchors' contact values exceeds 0.5.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "body/body_model.h"
#include "geometry/scene.h"
#include "geometry/table.h"
#include "losses/object_losses.h"
#include "nn/tensor.h"

namespace hoidini::eval {

struct MetricOptions {
  double fps = 20;
  double table_tolerance = geometry::Table::kHeightTolerance;  // m, the "at table height" band
  double contact_threshold = 0.4;   // an anchor is active above this contact value
  double contact_distance = 0.005;  // m, a hand touches the object within this distance
};

// One motion of F frames, world space. Optional fields may be left empty / null.
struct MotionInput {
  const body::BodyModel* body = nullptr;    // faces, anchors, hand parts
  nn::CView<float> body_vertices;           // [F, V, 3]: every vertex, skinned
  nn::CView<float> joints;                  // [F, 52, 3]
  const geometry::Scene* object = nullptr;  // the object's rest-frame mesh
  nn::CView<float> object_rot;              // [F, 3, 3] column convention
  nn::CView<float> object_trans;            // [F, 3]
  const geometry::Table* table = nullptr;
  nn::CView<float> contacts;  // [F, 60] optional, with targets
  nn::CView<float> targets;   // [F, 60, 3] world anchor targets (losses::contact_targets)
  const std::vector<losses::GoalPose>* goals = nullptr;  // optional, one sample's targets
  nn::CView<float> reference_contacts;                   // [F, 60] optional
};

struct FrameMetrics {
  bool resting = false;
  bool penetrating = false;
  // Whether each hand (left, right) touches the object: a vertex of its part within
  // contact_distance of the surface, or inside (geometric, not the motion's own contact labels).
  std::array<bool, 2> hand_contact{false, false};
  double depth_mm = 0;     // 0 when not penetrating
  double distance_mm = 0;  // shortest body-object distance; 0 when penetrating
};

struct Metrics {
  std::vector<FrameMetrics> frames;
  double penetration_mm = 0;  // 0 when no frame counts
  int64_t penetration_frames = 0;
  double floating_mm = 0;
  int64_t floating_frames = 0;
  int64_t resting_frames = 0;
  double contact_distance_mm = 0;
  int64_t active_anchors = 0;  // (frame, anchor) pairs in contact_distance_mm
  double anchor_surface_mm = 0;
  double goal_error_cm = 0;
  int64_t goal_frames = 0;
  double foot_skate_cm = 0;
  double jitter = 0;
  bool has_reference = false;
  int64_t contact_tp = 0, contact_fp = 0, contact_fn = 0;
  double contact_precision = 0, contact_recall = 0, contact_f1 = 0;  // 0 where undefined
};

Metrics compute_metrics(const MotionInput& motion, const MetricOptions& options = {});

}  // namespace hoidini::eval
