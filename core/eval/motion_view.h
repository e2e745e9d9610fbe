// One motion in the world as the quality checks (plausibility.h, prompt_checks.h) read it: the body
// (joints, global rotations, every skinned vertex), the object (pose per frame, its rest mesh), the
// table, and the metrics' per-frame geometric hand contact. Metres, Z up, column-convention
// rotations (DESIGN.md 4). Nothing is owned; everything outlives the view.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "body/body_model.h"
#include "body/skeleton.h"
#include "eval/metrics.h"
#include "geometry/scene.h"
#include "geometry/table.h"

namespace hoidini::eval {

struct MotionView {
  const body::BodyModel* body = nullptr;
  int64_t frames = 0;
  double fps = 20;
  const float* joints = nullptr;        // [F, 52, 3]
  const float* global_rot = nullptr;    // [F, 52, 3, 3]
  const float* vertices = nullptr;      // [F, V, 3], every body vertex
  const float* object_rot = nullptr;    // [F, 3, 3]
  const float* object_trans = nullptr;  // [F, 3]
  const geometry::Scene* object = nullptr;       // the object's rest mesh
  const geometry::Table* table = nullptr;
  const std::vector<FrameMetrics>* per_frame = nullptr;  // compute_metrics' frames: hand contact

  const float* joint(int64_t f, int j) const { return joints + 3 * (f * body::kJoints + j); }
  // Whether hand h (0 left, 1 right) touches the object at frame f; either hand for h = -1.
  bool touches(int64_t f, int h = -1) const;
  // Rest point p of the object posed at frame f.
  std::array<double, 3> object_point(int64_t f, const float* p) const;
  // The lowest height of the object's vertices at frame f.
  double object_low(int64_t f) const;
  // The largest distance any object vertex has moved between frames a and b (m).
  double object_motion(int64_t a, int64_t b) const;
};

// The person's own frame at the first frame: forward (the pelvis's +y, flattened) and right
// (forward turned -90 degrees about z), unit vectors in the floor plane.
struct PersonFrame {
  std::array<double, 3> forward{}, right{};
};
PersonFrame person_frame(const MotionView& m);

// The first and last frames in which a hand touches the object (-1, -1 when none does).
std::array<int64_t, 2> contact_span(const MotionView& m);

}  // namespace hoidini::eval
