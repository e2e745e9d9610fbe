// Named training set-ups: the network size and the training options that go with it.
//   tiny      CI and tests: a few seconds per hundred steps (d 32, 2 layers, 5 + 20 frames, 64 points).
//   embedded  the project's shipped model, sized so that one step of batch 32 takes about a second on
//             the 2-core build machine (d 256, 4 layers, 15 + 100 frames, 256 points); see docs/training.md.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "nn/cphoi_config.h"
#include "train/trainer.h"

namespace hoidini::train {

struct Preset {
  nn::CphoiConfig model;  // vocabulary empty: built from the training prompts
  TrainOptions train;
  int64_t steps = 0, val_every = 0, checkpoint_every = 0;
};

const std::vector<std::string>& preset_names();
// Throws Error naming the presets for an unknown name.
Preset training_preset(const std::string& name);

}  // namespace hoidini::train
