#include "quaternion.h"

#include <cmath>

#include "body/rotations.h"

namespace hoidini::api {

double quaternion_norm(const std::array<double, 4>& q) {
  return std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
}

std::array<double, 4> normalized_quaternion(const std::array<double, 4>& q) {
  const double n = quaternion_norm(q);
  return {q[0] / n, q[1] / n, q[2] / n, q[3] / n};
}

body::Mat3 xyzw_to_matrix(const std::array<double, 4>& xyzw) {
  const double n = quaternion_norm(xyzw);
  const double q[4] = {xyzw[3] / n, xyzw[0] / n, xyzw[1] / n, xyzw[2] / n};
  body::Mat3 r;
  body::quaternion_to_matrix<double>(r.data(), q);
  return r;
}

std::array<double, 4> matrix_to_xyzw(const body::Mat3& r) {
  double q[4];
  body::matrix_to_quaternion<double>(q, r.data());
  return {q[1], q[2], q[3], q[0]};
}

}  // namespace hoidini::api
