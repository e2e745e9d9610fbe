// The few 3-vector operations the geometry code needs, on std::array so that no Eigen type appears
// in public headers (DESIGN.md 3). ADL does not look in this namespace for std::array operands:
// code outside it brings the operators in with `using namespace hoidini::geometry;`.
#pragma once

#include <array>
#include <cmath>

namespace hoidini::geometry {

using Vec3f = std::array<float, 3>;
using Vec3d = std::array<double, 3>;

inline Vec3d to_d(const float* p) {
  return {p[0], p[1], p[2]};
}
inline Vec3f to_f(const Vec3d& a) {
  return {float(a[0]), float(a[1]), float(a[2])};
}
inline Vec3d operator+(const Vec3d& a, const Vec3d& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}
inline Vec3d operator-(const Vec3d& a, const Vec3d& b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
inline Vec3d operator*(double s, const Vec3d& a) {
  return {s * a[0], s * a[1], s * a[2]};
}
inline double dot(const Vec3d& a, const Vec3d& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline Vec3d cross(const Vec3d& a, const Vec3d& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double norm(const Vec3d& a) {
  return std::sqrt(dot(a, a));
}
// a / |a|, or zero for a zero vector (a degenerate face has no normal).
inline Vec3d normalized(const Vec3d& a) {
  const double n = norm(a);
  return n > 0 ? (1.0 / n) * a : Vec3d{0, 0, 0};
}

// A point under a rigid pose (r: 3x3 rotation, row-major, acting on column vectors; t: translation),
// in double whatever the inputs' type: R p + t (rest frame to world) and R^T (p - t) (back).
template <class T, class P>
Vec3d posed_point(const T* r, const T* t, const P* p) {
  Vec3d q;
  for (int c = 0; c < 3; ++c)
    q[c] = double(r[3 * c]) * double(p[0]) + double(r[3 * c + 1]) * double(p[1]) + double(r[3 * c + 2]) * double(p[2]) +
           double(t[c]);
  return q;
}
template <class T, class P>
Vec3d rest_point(const T* r, const T* t, const P* p) {
  const double d[3] = {double(p[0]) - double(t[0]), double(p[1]) - double(t[1]), double(p[2]) - double(t[2])};
  Vec3d q;
  for (int c = 0; c < 3; ++c) q[c] = double(r[c]) * d[0] + double(r[3 + c]) * d[1] + double(r[6 + c]) * d[2];
  return q;
}

}  // namespace hoidini::geometry
