// Surface extraction and mesh processing for the body generator: marching tetrahedra on a
// rectilinear grid (closed and manifold by construction on a closed field), quadric-ordered
// half-edge collapses that keep it so, and a tangential relaxation that keeps vertices on the field.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "body_gen/vec.h"

namespace hoidini::body_gen {

struct TriMesh {
  std::vector<V3> v;
  std::vector<std::array<int, 3>> f;
};

using Field = std::function<double(V3)>;

// Grid node coordinates per axis, increasing.
struct Grid {
  std::array<std::vector<double>, 3> c;
};
// Coordinates from lo to past hi: spacing `fine` inside [a, b] of each fine interval, growing by
// `grade` per metre of distance from it, never above `coarse`. Symmetric about 0 when lo = -hi.
struct FineInterval {
  double a, b, fine;
};
std::vector<double> axis_coords(double lo, double hi, double coarse, const std::vector<FineInterval>& fine,
                                double grade);

// The zero level set of f (negative inside), faces oriented outward. The grid must enclose the shape.
TriMesh extract_surface(const Field& f, const Grid& grid);

struct SimplifyOptions {
  Field max_edge;             // longest edge a collapse may create at a point; empty: unlimited
  std::vector<char> locked;   // vertices never removed (may be empty)
  int64_t target_faces = 0;   // stop at this many faces; 0: when no allowed collapse is left
  double min_quality = 0.25;  // new faces' 4 sqrt(3) area / sum of squared edges (1 = equilateral)
};
// Removes vertices by half-edge collapses (the survivor keeps its position), cheapest quadric error
// first; every collapse keeps a closed manifold closed and manifold, flips no face and makes no
// sliver. Compacts the mesh and returns, for each surviving vertex, its id before.
std::vector<int> simplify(TriMesh& m, const SimplifyOptions& opt);

// Moves vertices toward their neighbours' centroid within the tangent plane, then back onto the
// zero level set of f (Newton steps along its gradient).
void relax(TriMesh& m, const Field& f, int iterations);

std::vector<V3> vertex_normals(const TriMesh& m);
std::vector<std::vector<int>> vertex_neighbours(const TriMesh& m);
// Empty when every edge has exactly two faces traversing it in opposite directions and
// V - E + F = 2 (one closed genus-0 surface); otherwise what is wrong.
std::string closed_sphere_problem(const TriMesh& m);
double signed_volume(const TriMesh& m);

}  // namespace hoidini::body_gen
