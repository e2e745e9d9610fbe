// Physical plausibility of one motion, the figures that averages hide (docs/eval.md, "Checks"):
//   feet        each foot (its ankle joint) is planted while within plant_height of its lowest
//               height; a planted stretch's glide is the farthest its ankle gets (horizontally)
//               from where the stretch began; the largest glide (cm), and the steps: planted
//               stretches after the first whose ankle landed step_distance or more from where the
//               previous stretch ended;
//   table       the table as a solid top slab (table_thickness under the quad, its footprint): the
//               deepest any body vertex but the hands' and head's gets into it (cm), measured to the
//               nearest of its top, bottom and edge faces;
//   object      before the first contact and after the release (contact decided geometrically, a
//               hand surface within 5 mm: metrics.h), how far any object vertex moved (mm) and how
//               deep its lowest point sank under the table top (mm); over every frame, the deepest an
//               object vertex gets inside the posed body (mm, by the body mesh's inside test, to its
//               nearest surface), not counting the forearms and hands, which hold it (the hands'
//               penetration is metrics.h's); absent for a body mesh that is not watertight;
//   posture     the largest knee, elbow, hip and spine flexion (degrees, from the joint positions)
//               and the trunk's lean from vertical, each against its range.
// (Jitter is metrics.h's.) passed() holds when every figure is within its limit.
#pragma once

#include <cstdint>
#include <optional>

#include "eval/motion_view.h"

namespace hoidini::eval {

struct PlausibilityLimits {
  double plant_height = 0.025;     // m above the ankle's lowest height
  double step_distance = 0.05;     // m between planted stretches that makes a step
  double table_thickness = 0.04;   // m of the solid top
  double max_glide_cm = 5;
  double max_table_depth_cm = 1;
  double max_object_motion_mm = 5;  // before the first contact, after the release
  double max_sink_mm = 5;
  double max_object_in_body_mm = 10;
  double max_knee_deg = 150, max_elbow_deg = 155, max_hip_deg = 120, max_spine_deg = 60;
  double max_lean_deg = 45;
};

struct Plausibility {
  double max_foot_glide_cm = 0;
  int64_t steps = 0;
  double table_depth_cm = 0;
  bool touched = false;  // some hand touches the object in some frame
  int64_t first_contact = -1, last_contact = -1;
  double pre_contact_motion_mm = 0, pre_contact_sink_mm = 0;
  double post_release_motion_mm = 0, post_release_sink_mm = 0;
  std::optional<double> object_in_body_mm;  // absent: the body mesh is not watertight
  double knee_deg = 0, elbow_deg = 0, hip_deg = 0, spine_deg = 0, lean_deg = 0;
  // Every figure within its limit (an absent object_in_body_mm is not checked).
  bool passed(const PlausibilityLimits& limits = {}) const;
};

Plausibility plausibility(const MotionView& motion, const PlausibilityLimits& limits = {});

}  // namespace hoidini::eval
