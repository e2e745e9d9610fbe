// Area-weighted surface sampling (spec 12.6): a face drawn with probability proportional to its
// area (with replacement), then a uniform point on it from two uniforms u, v, folded back into the
// triangle when u + v > 1. Each point carries its face's unit normal normalize(e1 x e2).
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/mesh.h"
#include "nn/rng.h"

namespace hoidini::geometry {

struct SurfaceSamples {
  std::vector<float> points;   // [N, 3]
  std::vector<float> normals;  // [N, 3]
  std::vector<int32_t> faces;  // [N]
};

// Deterministic for a given Rng state; throws Error when n < 0 or the mesh has no area.
SurfaceSamples sample_surface(const Mesh& m, int64_t n, nn::Rng& rng);

}  // namespace hoidini::geometry
