#include "animation.h"

#include <cmath>

#include "body/skeleton.h"
#include "nn/check.h"

namespace hoidini::api {

namespace {

void check_size(const std::vector<float>& v, int64_t n, const char* field) {
  HOI_CHECK(static_cast<int64_t>(v.size()) == n, "animation: ", field, " has ", v.size(),
            " values, expected ", n);
  for (float x : v) HOI_CHECK(std::isfinite(x), "animation: ", field, " has a non-finite value");
}

// Rows orthonormal and determinant +1, within float rounding.
void check_rotations(const std::vector<float>& r, const char* field) {
  for (size_t k = 0; k + 9 <= r.size(); k += 9) {
    const float* m = r.data() + k;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double dot = 0;
        for (int c = 0; c < 3; ++c) dot += double(m[3 * i + c]) * m[3 * j + c];
        HOI_CHECK(std::abs(dot - (i == j)) < 1e-3, "animation: ", field, " rotation ", k / 9,
                  " is not orthonormal");
      }
    const double det = m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
                       m[2] * (m[3] * m[7] - m[4] * m[6]);
    HOI_CHECK(det > 0.99, "animation: ", field, " rotation ", k / 9, " is a reflection");
  }
}

}  // namespace

void Animation::validate() const {
  HOI_CHECK(frames > 0, "animation: no frames");
  HOI_CHECK(fps > 0 && std::isfinite(fps), "animation: fps must be positive");
  const int64_t J = body::kJoints;
  check_size(root_translation, frames * 3, "root_translation");
  check_size(local_rotations, frames * J * 9, "local_rotations");
  check_rotations(local_rotations, "local_rotations");
  check_size(joint_positions, frames * J * 3, "joint_positions");
  if (has_object()) {
    check_size(object_translation, frames * 3, "object_translation");
    check_size(object_rotation, frames * 9, "object_rotation");
    check_rotations(object_rotation, "object_rotation");
  } else {
    HOI_CHECK(object_rotation.empty(), "animation: object_rotation without object_translation");
  }
  if (has_contacts()) {
    HOI_CHECK(static_cast<int64_t>(contact.size()) == frames * body::kAnchors, "animation: contact has ",
              contact.size(), " values, expected ", frames * body::kAnchors);
    check_size(contact_points, frames * body::kAnchors * 3, "contact_points");
    HOI_CHECK(anchor_vertices.empty() || anchor_vertices.size() == size_t(body::kAnchors), "animation: anchor_vertices has ",
              anchor_vertices.size(), " values, expected ", body::kAnchors);
  }
}

}  // namespace hoidini::api
