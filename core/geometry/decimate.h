// Quadric-error edge-collapse decimation (Garland & Heckbert) that keeps a closed manifold mesh
// closed and manifold: a collapse is taken only when it passes the link condition (the edge's
// endpoints share exactly the two vertices opposite it), flips no face and creates no sliver.
// meshoptimizer 0.18 (simplify.h) does not check the link condition and leaves non-manifold edges
// on closed meshes (measured: 44 of 30k edges on a rounded box taken from 92k to 20k faces), which
// breaks the watertightness the inside test needs; this is the decimator for such meshes.
// Boundary vertices of an open mesh are kept in place. Deterministic: ties are broken by vertex id.
#pragma once

#include <cstdint>

#include "geometry/mesh.h"

namespace hoidini::geometry {

struct DecimateResult {
  Mesh mesh;
  int64_t faces_before = 0;
  int64_t faces_after = 0;  // the target, or more when no valid collapse was left
  double max_error = 0;     // largest quadric error of a collapse taken, in square metres
};

// Throws Error when target_faces < 4 or the mesh is invalid.
DecimateResult decimate(const Mesh& m, int64_t target_faces);

}  // namespace hoidini::geometry
