// How a forward pass runs: training (dropout on, BatchNorm on batch statistics) or evaluation.
#pragma once

#include <cstdint>

#include "nn/rng.h"

namespace hoidini::nn {

struct RunMode {
  bool training = false;
  // Base key of the counter-based dropout masks; every dropout site mixes in its own id, so one
  // forward pass draws independent masks and a re-run with the same key draws the same ones.
  uint64_t dropout_key = 0;

  uint64_t key(uint64_t site) const { return splitmix64(dropout_key ^ splitmix64(site)); }
  RunMode sub(uint64_t site) const { return {training, key(site)}; }
};

}  // namespace hoidini::nn
