// Small hand-made layouts and meshes for the loss tests: a BodyLossVertices whose two "hands" are
// given closed meshes (a cube, a sphere) instead of a body's, and helpers to place them.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/mesh.h"
#include "losses/body_vertices.h"

namespace hoidini::test {

// A layout over `rows` vertex rows: hand h is mesh[h] at rows [offset[h], offset[h] + V_h), its cap
// the mean of the rim rows given (local vertex indices); when cap_vertex[h] >= 0 that vertex of the
// mesh is replaced by the cap (its faces then use the cap index), so the cap lies on the surface.
// anchors are rows 0..59 modulo `rows`, arms and torso the rows given.
struct HandSpec {
  geometry::Mesh mesh;
  std::vector<int32_t> rim;  // local vertex indices
  int32_t cap_vertex = -1;
};
losses::BodyLossVertices synthetic_layout(int32_t rows, const std::array<HandSpec, 2>& hands,
                                          const std::array<int32_t, 2>& offset,
                                          std::vector<int32_t> arms = {}, std::vector<int32_t> torso = {});

// The rows' positions of a hand mesh: R (row-major) x + c for its vertices, written into verts
// [n, 3] at rows [offset, offset + V) (the replaced cap vertex's row is still written).
void place_mesh(std::vector<double>& verts, const geometry::Mesh& mesh, int32_t offset, const double* rot,
                const std::array<double, 3>& centre);

}  // namespace hoidini::test
