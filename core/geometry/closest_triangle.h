// Closest point of a triangle to a point (Ericson, Real-Time Collision Detection, 5.1.5), with the
// barycentric weights the losses need for analytic gradients. Double precision: the squared
// distances of shallow penetrations are small differences of large coordinates.
#pragma once

#include <algorithm>

#include "geometry/vec.h"

namespace hoidini::geometry {

struct TrianglePoint {
  Vec3d point;
  Vec3d bary;  // weights of a, b, c
};

// Closest point of segment ab: the fallback for a degenerate (zero-area) triangle.
inline Vec3d closest_on_segment(const Vec3d& p, const Vec3d& a, const Vec3d& b, double* t) {
  const Vec3d ab = b - a;
  const double len2 = dot(ab, ab);
  *t = len2 > 0 ? std::min(1.0, std::max(0.0, dot(p - a, ab) / len2)) : 0.0;
  return a + *t * ab;
}

inline TrianglePoint closest_on_triangle(const Vec3d& p, const Vec3d& a, const Vec3d& b, const Vec3d& c) {
  const Vec3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return {a, {1, 0, 0}};  // vertex region a
  const Vec3d bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return {b, {0, 1, 0}};  // vertex region b
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {  // edge ab
    const double v = d1 / (d1 - d3);
    return {a + v * ab, {1 - v, v, 0}};
  }
  const Vec3d cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return {c, {0, 0, 1}};  // vertex region c
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {  // edge ac
    const double w = d2 / (d2 - d6);
    return {a + w * ac, {1 - w, 0, w}};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {  // edge bc
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {b + w * (c - b), {0, 1 - w, w}};
  }
  if (!(va + vb + vc > 0)) {  // degenerate: the closest of the three edges
    double tab, tbc, tca;
    const Vec3d qab = closest_on_segment(p, a, b, &tab), qbc = closest_on_segment(p, b, c, &tbc),
                qca = closest_on_segment(p, c, a, &tca);
    const double dab = dot(p - qab, p - qab), dbc = dot(p - qbc, p - qbc), dca = dot(p - qca, p - qca);
    if (dab <= dbc && dab <= dca) return {qab, {1 - tab, tab, 0}};
    if (dbc <= dca) return {qbc, {0, 1 - tbc, tbc}};
    return {qca, {tca, 0, 1 - tca}};
  }
  const double denom = 1.0 / (va + vb + vc);  // interior
  const double v = vb * denom, w = vc * denom;
  return {a + v * ab + w * ac, {1 - v - w, v, w}};
}

}  // namespace hoidini::geometry
