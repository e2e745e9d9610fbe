// The body vertices the phase-2 losses read (spec 10.3, 11.2), gathered into one subset so that DNO
// skins only those (body/skinning.h SkinSet) instead of the whole mesh: the 60 contact anchors, the
// two watertight hand meshes of the penetration term, the arm and hand parts of the above-table term
// and the torso parts of the side-table term. Every phase-2 loss takes vertex positions
// [B, F, size(), 3] in this subset's order and the rows below index into it.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "body/body_model.h"
#include "body/skeleton.h"

namespace hoidini::losses {

// A hand mesh of body_model.h with its vertices given as rows of the subset.
struct HandRows {
  std::vector<int32_t> vertices;  // rows of the mesh's body vertices; local index i = vertices[i]
  std::vector<int32_t> rim;       // rows of the wrist rim; the cap vertex is their mean
  std::vector<int32_t> faces;     // [F, 3] local indices, vertices.size() = the cap
  // Points of the mesh: its vertices plus the cap, the |V_a| of the paper's normalisation.
  int64_t num_points() const { return static_cast<int64_t>(vertices.size()) + 1; }
};

struct BodyLossVertices {
  std::vector<int32_t> ids;                       // body vertex ids, ascending, unique: what to skin
  std::array<int32_t, body::kAnchors> anchors{};  // rows, left hand's 30 first
  std::array<HandRows, 2> hands;                  // left, right
  std::vector<int32_t> arms;                      // rows of the hands, forearms and arms, each vertex once
  std::vector<int32_t> torso;                     // rows of hips, spine, spine1, spine2
  int64_t size() const { return static_cast<int64_t>(ids.size()); }
};

// The subset of a validated model.
BodyLossVertices body_loss_vertices(const body::BodyModel& model);

}  // namespace hoidini::losses
