// A sample in the world: normalised features de-normalised and decoded (features.h), the body posed
// by forward kinematics and, when a vertex set is given, skinned. What the metrics, the contact plan
// and the evaluation read of a generated motion (the DNO objective runs its own templated decode,
// with its backward).
#pragma once

#include <cstdint>
#include <vector>

#include "body/body_model.h"
#include "body/skinning.h"
#include "nn/tensor.h"
#include "repr/normalizer.h"

namespace hoidini::repr {

struct WorldMotion {
  int64_t frames = 0;
  std::vector<float> local_rot, global_rot;  // [F, 52, 3, 3]
  std::vector<float> trans;                  // [F, 3] pelvis
  std::vector<float> joints;                 // [F, 52, 3] forward kinematics
  std::vector<float> object_rot;             // [F, 3, 3]
  std::vector<float> object_trans;           // [F, 3]
  std::vector<float> contacts;               // [F, 60] decoded values
  std::vector<float> local_points;           // [F, 60, 3] object rest frame
  std::vector<float> vertices;               // [F, n, 3] of the skin set; empty without one
};

// features [F, 721] normalised, tfm [4, 4] the processor transform; skin (optional) the vertices to
// pose, with the body's pose blend shapes when it has them.
WorldMotion world_motion(nn::CView<float> features, nn::CView<float> tfm, const Normalizer& normalizer,
                         const body::BodyModel& body, const body::SkinSet* skin = nullptr);

}  // namespace hoidini::repr
