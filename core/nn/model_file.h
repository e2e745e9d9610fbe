// A CPHOI model file: one safetensors file whose tensors are the network's parameters under the
// reference implementation's state_dict names, and whose __metadata__ holds the config (JSON),
// the text vocabulary (JSON array, compact text encoder) and free-form provenance entries.
// Tensors under the reserved prefixes (e.g. "normalizer.") are not parameters; callers read them
// from `file`.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "nn/cphoi_config.h"
#include "nn/param_store.h"
#include "nn/safetensors.h"

namespace hoidini::nn {

inline constexpr const char* kModelFormat = "hoidini-cphoi";
inline constexpr int kModelFormatVersion = 1;
// Prefixes of model-file tensors that are not network parameters.
inline const std::vector<std::string> kNonParameterPrefixes = {"normalizer."};

struct ModelFile {
  CphoiConfig config;
  ParamStore<float> params;
  std::map<std::string, std::string> metadata;  // provenance entries (everything but format/config/vocab)
  SafeTensorsFile file;
};

// Validates the file completely (format, config, every parameter's presence and shape).
ModelFile read_model(const std::string& path);

// Parameters + config (+ vocabulary) + provenance metadata, with extra non-parameter tensors
// already added to `writer` by the caller (e.g. the normaliser). Written atomically.
void write_model(const std::string& path, const CphoiConfig& cfg, const ParamStore<float>& params,
                 const std::map<std::string, std::string>& provenance = {}, SafeTensorsWriter writer = {});

}  // namespace hoidini::nn
