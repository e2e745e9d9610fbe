// Prompt adherence of a motion (`hoidini eval`'s columns, scripts/measure_prompts.py's definitions):
// the least distance from the head joint to the object's vertices; the largest tilt of the object's
// up axis; the wrist nearer to the object's bounding-box centre over the frames where the object's
// lowest vertex is 3 cm above its start ("none" if never); and the diversity of two motions.
#pragma once

#include <cstdint>
#include <string>

#include "geometry/mesh.h"

namespace hoidini::eval {

// A motion's world trajectory: joints [F, 52, 3], object rotation [F, 3, 3] (column convention)
// and translation [F, 3], as flat arrays.
struct Trajectory {
  int64_t frames = 0;
  const float* joints = nullptr;
  const float* object_rot = nullptr;
  const float* object_trans = nullptr;
};

struct Adherence {
  double head_distance_m = 0, max_tilt_deg = 0;
  std::string carrying_hand = "none";  // "left", "right" or "none"
};

Adherence prompt_adherence(const Trajectory& motion, const geometry::Mesh& object);

// The mean distance of the joints of two motions of equal length over frames [first, F) (m).
double motion_distance(const Trajectory& a, const Trajectory& b, int64_t first);

}  // namespace hoidini::eval
