#include "quaternion.h"

#include <cmath>

#include "body/rotations.h"

namespace hoidini::api {

body::Mat3 xyzw_to_matrix(const std::array<double, 4>& xyzw) {
  const double n = std::sqrt(xyzw[0] * xyzw[0] + xyzw[1] * xyzw[1] + xyzw[2] * xyzw[2] + xyzw[3] * xyzw[3]);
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
