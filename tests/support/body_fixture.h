// A small random body on the real 52-joint tree, for the skinning tests: random rest joints along the
// tree, vertices scattered around the joints, 1-4 random skinning influences per vertex and, on
// request, random pose blend shapes. Only the fields skinning reads are filled (no faces, hands or
// parts), so it is not meant for BodyModel::validate().
#pragma once

#include <cstdint>

#include "body/body_model.h"

namespace hoidini::test {

body::BodyModel random_body_model(int64_t vertices, bool pose_dirs, uint64_t seed);

}  // namespace hoidini::test
