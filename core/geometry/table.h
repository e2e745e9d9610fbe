// The tabletop of a scene (spec 11.1): a planar quad given by four corners, counter-clockwise seen
// from +z, with the footprint test and signed height the scene losses and metrics use. The
// reference reads its corners from GRAB's table mesh; ours are made from a centre, a size and a yaw.
#pragma once

#include <array>

#include "geometry/mesh.h"
#include "geometry/vec.h"

namespace hoidini::geometry {

class Table {
 public:
  // corners c1..c4 counter-clockwise from +z, coplanar; the normal must point up. Throws Error otherwise.
  explicit Table(const std::array<Vec3d, 4>& corners);
  // A rectangle of size_x by size_y (along its own axes, yaw-rotated about z) with its top at `height`.
  static Table rectangle(const Vec3d& top_center, double size_x, double size_y, double yaw);
  // DESIGN.md 4's canonical scene: 1.0 m (x) by 0.6 m (y) top at 0.75 m, its near edge 0.35 m ahead
  // of the body (which stands at the origin facing +y): rectangle(kCanonicalCentre, kCanonicalSize..., 0).
  static constexpr Vec3d kCanonicalCentre{0.0, 0.35 + 0.3, 0.75};
  static constexpr double kCanonicalSizeX = 1.0, kCanonicalSizeY = 0.6;
  static Table canonical();

  const std::array<Vec3d, 4>& corners() const { return c_; }
  const Vec3d& normal() const { return n_; }
  // d(x) = (x - c1) . n: positive above the top plane.
  double signed_height(const Vec3d& x) const { return dot(x - c_[0], n_); }
  // min_i (x_p - c_i) . m_i over the four inward edge normals, x_p the projection of x on the plane:
  // positive inside the footprint, the distance to the nearest edge.
  double edge_distance(const Vec3d& x) const;
  // The footprint test of the reference: edge_distance >= -1e-8.
  bool inside_footprint(const Vec3d& x) const { return edge_distance(x) >= -1e-8; }
  // The inward normal of the edge that edge_distance found nearest (for gradients).
  const Vec3d& edge_normal(int i) const { return m_[i]; }
  int nearest_edge(const Vec3d& x) const;
  // Whether `object` posed by rot (3x3, row-major) and trans sits at table height: its lowest vertex
  // at most `tolerance` above the top (or below it) and inside the footprint. Other poses are
  // "lifted" (the metrics' and phase 3's definition).
  bool at_table_height(const Mesh& object, const float* rot, const float* trans,
                       double tolerance = kHeightTolerance) const;
  static constexpr double kHeightTolerance = 0.005;  // m
  // A closed box mesh of the top (thickness below the plane) and four legs down to z = 0, to show the
  // table in exported files.
  Mesh mesh(double thickness = 0.03, double leg = 0.05) const;

 private:
  std::array<Vec3d, 4> c_;
  std::array<Vec3d, 4> m_;  // inward edge normals of e_i = c_{i+1} - c_i
  Vec3d n_;
};

}  // namespace hoidini::geometry
