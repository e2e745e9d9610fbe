#include "geometry/table.h"

#include <algorithm>
#include <cmath>

#include "nn/check.h"

namespace hoidini::geometry {

namespace {
// Appends an axis-aligned-in-its-frame box: centre, half extents along (u, v, up), as 12 outward triangles.
void add_box(Mesh& m, const Vec3d& c, const Vec3d& u, const Vec3d& v, double hu, double hv, double hz) {
  const int32_t base = static_cast<int32_t>(m.num_vertices());
  for (int k = 0; k < 8; ++k) {
    const double su = (k & 1) ? hu : -hu, sv = (k & 2) ? hv : -hv, sz = (k & 4) ? hz : -hz;
    const Vec3d p = c + su * u + sv * v + Vec3d{0, 0, sz};
    for (int i = 0; i < 3; ++i) m.vertices.push_back(static_cast<float>(p[i]));
  }
  // Faces of the cube with corner index bits (u, v, z), counter-clockwise seen from outside.
  static const int32_t f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                   {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f)
    for (int i = 0; i < 3; ++i) m.faces.push_back(base + t[i]);
}
}  // namespace

Table::Table(const std::array<Vec3d, 4>& corners) : c_(corners) {
  n_ = normalized(cross(c_[1] - c_[0], c_[2] - c_[0]));
  HOI_CHECK(n_[2] > 0, "table: corners must be counter-clockwise seen from above (normal z ", n_[2], ")");
  for (int i = 0; i < 4; ++i) {
    const Vec3d e = c_[(i + 1) % 4] - c_[i];
    HOI_CHECK(norm(e) > 1e-6, "table: corners ", i, " and ", (i + 1) % 4, " coincide");
    HOI_CHECK(std::abs(dot(c_[i] - c_[0], n_)) < 1e-6, "table: corner ", i, " is off the plane");
    m_[i] = (1.0 / norm(e)) * cross(n_, e);
  }
}

Table Table::rectangle(const Vec3d& top_center, double size_x, double size_y, double yaw) {
  HOI_CHECK(size_x > 0 && size_y > 0, "table: sizes must be positive");
  const Vec3d u{std::cos(yaw), std::sin(yaw), 0}, v{-std::sin(yaw), std::cos(yaw), 0};
  const double hx = size_x / 2, hy = size_y / 2;
  return Table({top_center - hx * u - hy * v, top_center + hx * u - hy * v, top_center + hx * u + hy * v,
                top_center - hx * u + hy * v});
}

Table Table::canonical() { return rectangle(kCanonicalCentre, kCanonicalSizeX, kCanonicalSizeY, 0.0); }

double Table::edge_distance(const Vec3d& x) const {
  const Vec3d p = x - signed_height(x) * n_;
  double d = INFINITY;
  for (int i = 0; i < 4; ++i) d = std::min(d, dot(p - c_[i], m_[i]));
  return d;
}

int Table::nearest_edge(const Vec3d& x) const {
  const Vec3d p = x - signed_height(x) * n_;
  int best = 0;
  for (int i = 1; i < 4; ++i)
    if (dot(p - c_[i], m_[i]) < dot(p - c_[best], m_[best])) best = i;
  return best;
}

bool Table::at_table_height(const Mesh& object, const float* rot, const float* trans,
                            double tolerance) const {
  Vec3d lowest{0, 0, INFINITY};
  double lowest_h = INFINITY;
  for (int64_t i = 0; i < object.num_vertices(); ++i) {
    const Vec3d w = posed_point(rot, trans, object.vertex(i));
    const double h = signed_height(w);
    if (h < lowest_h) lowest_h = h, lowest = w;
  }
  return lowest_h <= tolerance && inside_footprint(lowest);
}

Mesh Table::mesh(double thickness, double leg) const {
  const Vec3d center = 0.25 * (c_[0] + c_[1] + c_[2] + c_[3]);
  const Vec3d u = normalized(c_[1] - c_[0]), v = normalized(c_[3] - c_[0]);
  const double hu = norm(c_[1] - c_[0]) / 2, hv = norm(c_[3] - c_[0]) / 2;
  Mesh m;
  add_box(m, center - Vec3d{0, 0, thickness / 2}, u, v, hu, hv, thickness / 2);
  const double top = center[2] - thickness;
  for (int k = 0; k < 4; ++k) {
    const double su = (k & 1) ? 1 : -1, sv = (k & 2) ? 1 : -1;
    const Vec3d foot = center + (su * (hu - leg)) * u + (sv * (hv - leg)) * v;
    add_box(m, {foot[0], foot[1], top / 2}, u, v, leg / 2, leg / 2, top / 2);
  }
  return m;
}

}  // namespace hoidini::geometry
