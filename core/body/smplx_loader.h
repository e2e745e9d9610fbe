// Loads a user's SMPL-X model into a BodyModel (the paper profile's body, spec 2).
//
// SMPL-X is licensed: nothing derived from it is committed. Everything here is computed at load
// time from the user's files: the neutral model at beta = 0 (v_shaped = v_template, J =
// J_regressor * v_template) with a flat hand mean (a zero hand pose is a flat hand), reduced from
// SMPL-X's 55 joints to the 52 of skeleton.h. The jaw and eye skin weights merge into the head, which
// is exact while jaw and eyes are not posed; their pose blend shapes are dropped.
//
// Frame: SMPL-X is Y up facing +z; a BodyModel is Z up facing +y (body_model.h). The loader rotates
// the rest data by C = kSmplxToBody, (x, y, z) -> (-x, z, y), and records it in
// BodyModel::source_rotation. A pose given for the SMPL-X file (the reference implementation's
// global_orient R_0 and local rotations R_j) is the same motion here with R_0 C^T and C R_j C^T; the
// root translation as pelvis world position (spec 1) is unchanged.
//
// Every problem raises hoidini::Error with one line naming the file and the key.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "body/body_model.h"

namespace hoidini::body {

inline constexpr int kManoVertices = 778;  // per hand, in MANO order
inline constexpr int kSmplxJoints = 55;
// Row-major 3x3: SMPL-X coordinates (Y up, facing +z) to body coordinates (Z up, facing +y).
inline constexpr std::array<float, 9> kSmplxToBody = {-1, 0, 0, 0, 0, 1, 0, 1, 0};

struct SmplxPaths {
  std::string model;         // SMPLX_NEUTRAL.npz
  std::string hand_ids;      // JSON {"left_hand": [778 ids], "right_hand": [778 ids]}, MANO order
                             // (MANO_SMPLX_vertex_ids.pkl through scripts/smplx_pickles_to_json.py)
  std::string segmentation;  // smplx_vert_segmentation.json: part name -> vertex ids
  std::string anchors;       // mano_contact_anchors_data.json: "anchor_indices" = 30 MANO vertex ids
};

// Which vertex set the penetration hand meshes are cut from (spec 2.3 / 2.5).
enum class HandMeshSource {
  Segmentation,  // {side}Hand + {side}HandIndex1 of the segmentation, as the reference does
  Mano,          // the 778 MANO vertex ids
};

struct SmplxOptions {
  // Target face count of each closed hand mesh (spec 2.5), simplified on the rest pose by
  // meshoptimizer (geometry/simplify.h), which keeps only original vertices; 0 keeps them unsimplified.
  // A result that is no longer watertight is an error.
  int hand_faces = 1100;
  HandMeshSource hand_source = HandMeshSource::Segmentation;
};

BodyModel load_smplx(const SmplxPaths& paths, const SmplxOptions& options = {});

// The closed hand mesh of the faces whose three vertices are in `hand_vertices` (body ids): the one
// boundary loop they leave (the wrist) becomes the rim, closed by a fan to a cap vertex. Faces keep the
// body's orientation; the cap is local index vertices.size(). `origin` names the set in errors.
HandMesh close_hand_mesh(const std::vector<int32_t>& body_faces, const std::vector<int32_t>& hand_vertices,
                         const std::string& origin);

}  // namespace hoidini::body
