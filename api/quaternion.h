// Unit quaternions in the result files' (x, y, z, w) order <-> column-convention rotation matrices
// (row-major 3x3, DESIGN.md 4).
#pragma once

#include <array>

#include "body/pose.h"

namespace hoidini::api {

// sqrt(x² + y² + z² + w²), summed in that order.
double quaternion_norm(const std::array<double, 4>& q);
// q divided by its norm; q must not be zero.
std::array<double, 4> normalized_quaternion(const std::array<double, 4>& q);
// Normalises q first; q must not be zero.
body::Mat3 xyzw_to_matrix(const std::array<double, 4>& q);
std::array<double, 4> matrix_to_xyzw(const body::Mat3& r);

}  // namespace hoidini::api
