// Simplification to a face count with meshoptimizer's edge-collapse simplifier (spec 12.6: objects
// go to 3000 faces for contact snapping and penetration). The mesh is welded first (clean.h):
// collapses cannot cross a seam between vertices that merely share a position. meshoptimizer 0.18
// does not check the link condition and can leave non-manifold edges on a closed mesh; where the
// result must stay watertight (the inside test), use decimate.h instead.
#pragma once

#include <cstdint>

#include "geometry/mesh.h"

namespace hoidini::geometry {

struct SimplifyOptions {
  // Largest allowed deviation, relative to the mesh extent. 1 means unbounded: like the reference's
  // quadric decimation, the face count alone decides.
  float max_relative_error = 1.0f;
  bool lock_border = false;  // keep boundary vertices of an open mesh in place
};

struct SimplifyResult {
  Mesh mesh;
  int64_t faces_before = 0;  // after welding
  int64_t faces_after = 0;   // at most the target; more only when topology or the error bound stopped it
  float relative_error = 0;  // as meshoptimizer reports it
  float absolute_error = 0;  // the same in metres
};

// A target at or above the welded face count returns the welded mesh, not simplified. Throws Error when
// target_faces < 1 or the mesh is invalid.
SimplifyResult simplify(const Mesh& m, int64_t target_faces, const SimplifyOptions& options = {});

}  // namespace hoidini::geometry
