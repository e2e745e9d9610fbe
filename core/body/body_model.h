// A body model as data: the rest mesh, its skinning, the skeleton's rest joints, the contact anchors,
// the watertight hand meshes used for penetration, and the vertex part sets the losses need.
//
// Two loaders fill it: the built-in body (committed assets made by tools/, the embedded profile) and
// a user's SMPL-X model (computed at load time, never committed). Conventions (DESIGN.md 4): metres,
// Z up, the body standing at the origin facing +y, every local rest rotation identity (so a pose of
// all-identity rotations is the rest pose), joint order of skeleton.h.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "body/skeleton.h"

namespace hoidini::body {

// Vertex part sets, named as the SMPL-X segmentation names them.
enum class Part {
  LeftHand, RightHand,        // hand + finger vertices (SMPL-X leftHand + leftHandIndex1)
  LeftForeArm, RightForeArm,
  LeftArm, RightArm,
  Hips, Spine, Spine1, Spine2,  // the torso sets of the side-table loss (spec 11.2)
};
const char* part_name(Part p);

// A closed hand surface for the penetration losses: vertices are body vertices (posed with the
// body), plus one wrist-cap vertex placed at the mean of the rim vertices in every pose.
struct HandMesh {
  std::vector<int32_t> vertices;  // body vertex ids
  std::vector<int32_t> rim;       // body vertex ids around the wrist opening, closed by the cap
  std::vector<int32_t> faces;     // [F, 3] local indices: 0..vertices.size()-1 = vertices, vertices.size() = cap
};

struct BodyModel {
  std::string name;                        // "builtin" or the SMPL-X file it was loaded from
  // Rest (bind) pose.
  std::vector<float> rest_vertices;        // [V, 3]
  std::vector<int32_t> faces;              // [F, 3], outward counter-clockwise, closed surface
  std::array<float, 3 * kJoints> rest_joints{};  // [52, 3] world rest positions
  // Linear blend skinning, sparse: the influences of vertex v are entries
  // [skin_offsets[v], skin_offsets[v+1]) of skin_joints / skin_weights, weights summing to 1.
  std::vector<int32_t> skin_offsets, skin_joints;
  std::vector<float> skin_weights;
  // Optional pose blend shapes (SMPL-X posedirs restricted to the 51 non-root joints):
  // [V * 3, 51 * 9], offsets added to the rest vertices from (R_j - I) of each non-root joint j.
  std::vector<float> pose_dirs;
  // Contact anchors (spec 2.4): 30 vertex ids per hand, left first.
  std::array<int32_t, kAnchors> anchors{};
  std::array<HandMesh, 2> hands;           // left, right
  std::map<Part, std::vector<int32_t>> parts;
  // Row-major rotation C that took the source model's coordinates into this frame: identity for the
  // built-in body, smplx_loader.h's kSmplxToBody for SMPL-X (Y up). A pose of the source model is
  // the same motion here with root rotation R_0 C^T and local rotations C R_j C^T.
  std::array<float, 9> source_rotation = {1, 0, 0, 0, 1, 0, 0, 0, 1};

  int64_t num_vertices() const { return static_cast<int64_t>(rest_vertices.size() / 3); }
  int64_t num_faces() const { return static_cast<int64_t>(faces.size() / 3); }
  bool has_pose_dirs() const { return !pose_dirs.empty(); }
  // Structural checks (sizes, index ranges, weights sum to 1, parts and anchors present); throws Error.
  void validate() const;
};

// The joint with the largest skin weight of vertex v (the first of equal ones).
int dominant_joint(const BodyModel& model, int64_t v);

}  // namespace hoidini::body
