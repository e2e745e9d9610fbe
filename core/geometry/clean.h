// Mesh clean-up shared by the loader and the simplifier: formats store a vertex per corner or per
// (position, normal, uv), but the queries and the topology need one vertex per position.
#pragma once

#include <cstdint>

#include "geometry/mesh.h"

namespace hoidini::geometry {

struct CleanReport {
  int64_t merged_vertices = 0;   // duplicates of an earlier vertex's exact position
  int64_t dropped_faces = 0;     // a repeated vertex (after merging)
  int64_t dropped_vertices = 0;  // used by no remaining face
};

// In place: merges vertices with bit-identical positions (-0 == +0), drops faces left with a repeated
// vertex, then drops unused vertices. Vertex order is first-use order, so the result is
// deterministic. A face of three distinct but collinear vertices stays: its edges pair with its
// neighbours', so removing it would open a closed mesh (and no query is hurt by zero area).
CleanReport clean(Mesh& m);

}  // namespace hoidini::geometry
