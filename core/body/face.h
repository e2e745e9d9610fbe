// Points of the face that the quality checks (eval/prompt_checks.h) measure against, defined on any
// body model from its rest surface, and carried rigidly by the head joint.
//   mouth: the frontmost rest vertex skinned mostly to the head, within 2 cm of the midline and
//          between 3 cm below and 1 cm above the head joint (the built-in body's lips; SMPL-X's
//          head joint sits at the same height, between the upper lip and the nose).
// The body faces +y in its rest pose (DESIGN.md 4).
#pragma once

#include <array>
#include <optional>

#include "body/body_model.h"

namespace hoidini::body {

// The rest-pose mouth point [3]. Throws Error when the model has no such vertex; the find_ form
// returns nothing instead.
std::array<double, 3> rest_mouth_point(const BodyModel& model);
std::optional<std::array<double, 3>> find_rest_mouth_point(const BodyModel& model);

// A rest point carried by joint j of a posed frame: joints [52, 3] and global rotations [52, 3, 3]
// (column convention) of that frame.
std::array<double, 3> posed_on_joint(const BodyModel& model, int j, const std::array<double, 3>& rest_point,
                                     const float* joints, const float* global_rot);

}  // namespace hoidini::body
