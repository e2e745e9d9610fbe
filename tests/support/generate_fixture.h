// A tiny CPHOI model of the real representation (721 features, 15 + 100 frames, T = 8, compact text):
// tiny_cphoi_config()'s network widths, default-initialised, for the sampler and `hoidini generate`
// tests, and its model file with an identity normaliser (mean 0, std 1).
#pragma once

#include <cstdint>
#include <string>

#include "nn/cphoi_config.h"

namespace hoidini::test {

nn::CphoiConfig tiny_generate_config();
// init_default(seed) parameters, config, vocabulary and normaliser, written with nn::write_model.
void write_tiny_model(const std::string& path, uint64_t seed,
                      const nn::CphoiConfig& cfg = tiny_generate_config());
// FNV-1a 64 of a file's bytes as 16 hex digits (what a sample's provenance names its model by),
// computed independently of the binary.
std::string fnv1a64_of_file(const std::string& path);

}  // namespace hoidini::test
