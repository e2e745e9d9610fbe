// A tiny CPHOI model of the real representation (721 features, 15 + 100 frames, T = 8, compact text):
// tiny_cphoi_config()'s network widths, default-initialised, for the sampler and `hoidini generate`
// tests, and its model file with an identity normaliser (mean 0, std 1).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "nn/cphoi_config.h"

namespace hoidini::test {

nn::CphoiConfig tiny_generate_config();
// init_default(seed) parameters, config, vocabulary and normaliser, written with nn::write_model.
void write_tiny_model(const std::string& path, uint64_t seed,
                      const nn::CphoiConfig& cfg = tiny_generate_config());
// FNV-1a 64 of a file's bytes as 16 hex digits (what a sample's provenance names its model by),
// computed independently of the binary.
std::string fnv1a64_of_file(const std::string& path);

// A file's bytes ("" when missing).
std::string read_all(const std::string& path);
// An empty directory `name` of the running test (ctest runs a file's tests in parallel, each in
// its own directory): <work dir>/<prefix>_<test name>/<name>.
std::string fresh_dir(const std::string& prefix, const std::string& name);
// The file names in a directory, sorted (empty when it does not exist).
std::vector<std::string> files_in(const std::string& dir);

}  // namespace hoidini::test
