// Small double-precision 3-vector for the body generator. The generator is compiled without FMA
// contraction so that its output is the same bytes on every x86-64 machine.
#pragma once

#include <cmath>

namespace hoidini::body_gen {

struct V3 {
  double x = 0, y = 0, z = 0;
  double operator[](int i) const { return i == 0 ? x : i == 1 ? y : z; }
  double& operator[](int i) { return i == 0 ? x : i == 1 ? y : z; }
};

inline V3 operator+(V3 a, V3 b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
inline V3 operator-(V3 a, V3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline V3 operator-(V3 a) {
  return {-a.x, -a.y, -a.z};
}
inline V3 operator*(V3 a, double s) {
  return {a.x * s, a.y * s, a.z * s};
}
inline V3 operator*(double s, V3 a) {
  return a * s;
}
inline V3& operator+=(V3& a, V3 b) {
  return a = a + b;
}
inline V3& operator-=(V3& a, V3 b) {
  return a = a - b;
}
inline double dot(V3 a, V3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline V3 cross(V3 a, V3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(V3 a) {
  return std::sqrt(dot(a, a));
}
inline V3 normalize(V3 a) {
  const double n = norm(a);
  return n > 0 ? a * (1.0 / n) : V3{};
}
inline V3 mirror_x(V3 a) {
  return {-a.x, a.y, a.z};
}

}  // namespace hoidini::body_gen
