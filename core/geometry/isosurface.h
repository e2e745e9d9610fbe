// Extracts the zero level set of a scalar field (negative inside) as a triangle mesh by marching
// tetrahedra on the Kuhn decomposition of a regular grid (six tetrahedra per cube around its main
// diagonal; neighbouring cubes split their shared faces the same way). Unlike marching cubes it has
// no ambiguous cases: when the field is positive on the whole grid boundary, the result is always a
// closed, manifold, outward-oriented surface. Used to build the procedural object library.
#pragma once

#include <functional>

#include "geometry/mesh.h"

namespace hoidini::geometry {

struct Grid {
  Vec3d origin{};              // sample (0, 0, 0)
  double step = 0;             // spacing, the same on every axis
  int nx = 0, ny = 0, nz = 0;  // samples per axis
};

// A grid with spacing `step` covering [lo, hi] plus a margin of two steps on every side.
Grid grid_around(const Vec3d& lo, const Vec3d& hi, double step);

// field(p) < 0 inside; zero counts as outside. It is sampled in parallel, so it must be
// thread-safe. When `distance_bound` is set the field must be 1-Lipschitz (a signed distance or a
// bound built from them with min, max and smooth min): blocks whose centre value exceeds their
// radius cannot hold surface and are not sampled inside, which gives the same mesh in a fraction of
// the time. Crossing points are placed by linear interpolation, kept at least 0.1% of an edge away
// from its ends so that no two vertices coincide. Throws Error when the field is negative on the
// grid boundary (the surface would be cut open) or the grid is invalid.
Mesh extract_isosurface(const std::function<double(const Vec3d&)>& field, const Grid& grid,
                        bool distance_bound = false);

}  // namespace hoidini::geometry
