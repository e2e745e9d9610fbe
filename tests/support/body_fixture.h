// A small random body on the real 52-joint tree, for the skinning tests: random rest joints along the
// tree, vertices scattered around the joints, 1-4 random skinning influences per vertex and, on
// request, random pose blend shapes. Only the fields skinning reads are filled (no faces, hands or
// parts), so it is not meant for BodyModel::validate().
#pragma once

#include <cstdint>

#include "body/body_model.h"
#include "nn/safetensors.h"

namespace hoidini::test {

body::BodyModel random_body_model(int64_t vertices, bool pose_dirs, uint64_t seed);

// The random model a PyTorch twin wrote (model.rest_vertices, model.rest_joints, dense
// model.weights [V, 52], optional model.pose_dirs) with its dense weights made sparse. Only what
// skinning reads is filled (no faces, anchors or parts).
body::BodyModel read_twin_body(const nn::SafeTensorsFile& f);

}  // namespace hoidini::test
