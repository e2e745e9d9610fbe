// Signed-distance building blocks for tools/make_objects: exact distances combined with min, max
// and the polynomial smooth min, so every object field stays 1-Lipschitz (what the isosurface
// block skipping relies on). Only + - * / and sqrt are used: IEEE rounds them identically on
// every machine, which keeps the generated meshes byte-identical (no sin/cos/pow from libm).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "geometry/vec.h"

namespace hoidini::tools::sdf {

using geometry::Vec3d;
using geometry::operator+;  // std::array operands: ADL would not find them
using geometry::operator-;
using geometry::operator*;

struct P2 {
  double x, y;
};

inline double len(double x, double y) {
  return std::sqrt(x * x + y * y);
}
inline double len(double x, double y, double z) {
  return std::sqrt(x * x + y * y + z * z);
}

// Smooth union with blend width k (Quilez's quadratic smin); k = 0 is min.
inline double smin(double a, double b, double k) {
  if (k <= 0) return std::min(a, b);
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}
inline double subtract(double a, double b) {
  return std::max(a, -b);
}  // a minus b

inline double sphere(const Vec3d& p, const Vec3d& c, double r) {
  return len(p[0] - c[0], p[1] - c[1], p[2] - c[2]) - r;
}

// Box of half extents h centred at c, every edge rounded with radius r (r < min h).
inline double round_box(const Vec3d& p, const Vec3d& c, const Vec3d& h, double r) {
  double q[3], out = 0, in = -1e30;
  for (int k = 0; k < 3; ++k) {
    q[k] = std::abs(p[k] - c[k]) - (h[k] - r);
    out += std::max(q[k], 0.0) * std::max(q[k], 0.0);
    in = std::max(in, q[k]);
  }
  return std::sqrt(out) + std::min(in, 0.0) - r;
}

// A 2D shape of signed distance d2 in the plane across axis `axis`, extruded to half length h
// along it (about centre coordinate c), its rims rounded with radius r.
inline double extrude(double d2, double along, double c, double h, double r) {
  const double wx = d2 + r, wy = std::abs(along - c) - (h - r);
  return std::min(std::max(wx, wy), 0.0) + len(std::max(wx, 0.0), std::max(wy, 0.0)) - r;
}

// Rectangle of half extents (hx, hy) with corner radius r, centred at the origin.
inline double round_rect(double x, double y, double hx, double hy, double r) {
  const double qx = std::abs(x) - (hx - r), qy = std::abs(y) - (hy - r);
  return len(std::max(qx, 0.0), std::max(qy, 0.0)) + std::min(std::max(qx, qy), 0.0) - r;
}

// Torus in the plane spanned by axes a and b (normal along the third), ring radius R, tube r.
inline double torus(const Vec3d& p, const Vec3d& c, int a, int b, double R, double r) {
  const int n = 3 - a - b;
  return len(len(p[a] - c[a], p[b] - c[b]) - R, p[n] - c[n]) - r;
}

// Capsule with radii ra at a and rb at b (Quilez's round cone): a tapered, rounded segment.
inline double round_cone(const Vec3d& p, const Vec3d& a, const Vec3d& b, double ra, double rb) {
  const Vec3d ba = b - a, pa = p - a;
  const double l2 = geometry::dot(ba, ba), rr = ra - rb, a2 = l2 - rr * rr, il2 = 1.0 / l2;
  const double y = geometry::dot(pa, ba), z = y - l2;
  const Vec3d xv = l2 * pa - y * ba;
  const double x2 = geometry::dot(xv, xv), y2 = y * y * l2, z2 = z * z * l2;
  const double k = (rr >= 0 ? 1.0 : -1.0) * rr * rr * x2;
  if ((z >= 0 ? 1.0 : -1.0) * a2 * z2 > k) return std::sqrt(x2 + z2) * il2 - rb;
  if ((y >= 0 ? 1.0 : -1.0) * a2 * y2 < k) return std::sqrt(x2 + y2) * il2 - ra;
  return (std::sqrt(x2 * a2 * il2) + y * rr) * il2 - ra;
}

// Signed distance to a closed polygon (Quilez's sdPolygon), negative inside.
class Polygon {
 public:
  explicit Polygon(std::vector<P2> v) : v_(std::move(v)) {}
  double operator()(P2 p) const {
    double d = (p.x - v_[0].x) * (p.x - v_[0].x) + (p.y - v_[0].y) * (p.y - v_[0].y);
    double s = 1;
    for (size_t i = 0, j = v_.size() - 1; i < v_.size(); j = i, ++i) {
      const double ex = v_[j].x - v_[i].x, ey = v_[j].y - v_[i].y;
      const double wx = p.x - v_[i].x, wy = p.y - v_[i].y;
      const double t = std::clamp((wx * ex + wy * ey) / (ex * ex + ey * ey), 0.0, 1.0);
      const double bx = wx - ex * t, by = wy - ey * t;
      d = std::min(d, bx * bx + by * by);
      const bool c1 = p.y >= v_[i].y, c2 = p.y<v_[j].y, c3 = ex * wy> ey * wx;
      if ((c1 && c2 && c3) || (!c1 && !c2 && !c3)) s = -s;
    }
    return s * std::sqrt(d);
  }

 private:
  std::vector<P2> v_;
};

// A solid of revolution about the z axis (through x = y = 0) from its half profile: (r, z) points
// with r >= 0, starting and ending on the axis. The profile is mirrored to r < 0 so the axis is
// not a boundary.
class Revolved {
 public:
  explicit Revolved(const std::vector<P2>& half) : poly_(mirror(half)) {}
  double operator()(const Vec3d& p) const { return poly_({len(p[0], p[1]), p[2]}); }

 private:
  static std::vector<P2> mirror(const std::vector<P2>& half) {
    std::vector<P2> v = half;
    for (size_t i = half.size() - 1; i-- > 1;) v.push_back({-half[i].x, half[i].y});
    return v;
  }
  Polygon poly_;
};

}  // namespace hoidini::tools::sdf
