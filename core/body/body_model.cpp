#include "body/body_model.h"

#include <cmath>

#include "nn/check.h"

namespace hoidini::body {

const char* part_name(Part p) {
  switch (p) {
    case Part::LeftHand: return "leftHand";
    case Part::RightHand: return "rightHand";
    case Part::LeftForeArm: return "leftForeArm";
    case Part::RightForeArm: return "rightForeArm";
    case Part::LeftArm: return "leftArm";
    case Part::RightArm: return "rightArm";
    case Part::Hips: return "hips";
    case Part::Spine: return "spine";
    case Part::Spine1: return "spine1";
    case Part::Spine2: return "spine2";
  }
  return "?";
}

void BodyModel::validate() const {
  const int64_t v = num_vertices();
  HOI_CHECK(v > 0 && rest_vertices.size() == static_cast<size_t>(3 * v), name, ": no rest vertices");
  HOI_CHECK(!faces.empty() && faces.size() % 3 == 0, name, ": faces must be triangles");
  for (int32_t i : faces) HOI_CHECK(i >= 0 && i < v, name, ": face index ", i, " out of range");
  for (float x : rest_vertices) HOI_CHECK(std::isfinite(x), name, ": non-finite rest vertex");
  HOI_CHECK(skin_offsets.size() == static_cast<size_t>(v + 1) && skin_offsets.front() == 0 &&
                skin_joints.size() == skin_weights.size() &&
                static_cast<size_t>(skin_offsets.back()) == skin_joints.size(),
            name, ": skinning tables are inconsistent");
  for (int64_t i = 0; i < v; ++i) {
    HOI_CHECK(skin_offsets[i + 1] > skin_offsets[i], name, ": vertex ", i, " has no skinning influence");
    double sum = 0;
    for (int32_t k = skin_offsets[i]; k < skin_offsets[i + 1]; ++k) {
      HOI_CHECK(skin_joints[k] >= 0 && skin_joints[k] < kJoints, name, ": vertex ", i, " skinned to joint ",
                skin_joints[k]);
      HOI_CHECK(skin_weights[k] >= 0, name, ": negative skinning weight at vertex ", i);
      sum += skin_weights[k];
    }
    HOI_CHECK(std::abs(sum - 1.0) < 1e-4, name, ": skinning weights of vertex ", i, " sum to ", sum);
  }
  HOI_CHECK(pose_dirs.empty() || pose_dirs.size() == static_cast<size_t>(v * 3 * (kJoints - 1) * 9), name,
            ": pose blend shapes must be [V*3, 51*9]");
  for (int32_t a : anchors) HOI_CHECK(a >= 0 && a < v, name, ": anchor vertex ", a, " out of range");
  for (const HandMesh& h : hands) {
    HOI_CHECK(!h.vertices.empty() && !h.rim.empty() && !h.faces.empty(), name, ": a hand mesh is empty");
    for (int32_t i : h.vertices) HOI_CHECK(i >= 0 && i < v, name, ": hand mesh vertex ", i, " out of range");
    for (int32_t i : h.rim) HOI_CHECK(i >= 0 && i < v, name, ": hand rim vertex ", i, " out of range");
    for (int32_t i : h.faces)
      HOI_CHECK(i >= 0 && i <= static_cast<int32_t>(h.vertices.size()), name, ": hand face index ", i,
                " out of range");
  }
  for (Part p : {Part::LeftHand, Part::RightHand, Part::LeftForeArm, Part::RightForeArm, Part::LeftArm,
                 Part::RightArm, Part::Hips, Part::Spine, Part::Spine1, Part::Spine2}) {
    const auto it = parts.find(p);
    HOI_CHECK(it != parts.end() && !it->second.empty(), name, ": part ", part_name(p), " is missing");
    for (int32_t i : it->second) HOI_CHECK(i >= 0 && i < v, name, ": part ", part_name(p), " vertex out of range");
  }
}

int dominant_joint(const BodyModel& m, int64_t v) {
  int joint = -1;
  float weight = 0;
  for (int32_t k = m.skin_offsets[v]; k < m.skin_offsets[v + 1]; ++k)
    if (m.skin_weights[k] > weight) weight = m.skin_weights[k], joint = m.skin_joints[k];
  return joint;
}

}  // namespace hoidini::body
