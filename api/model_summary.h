// A JSON description of a model file: format, config, parameter counts per module, provenance.
// Used by `hoidini info` and, later, the service's /v1/info.
#pragma once

#include <nlohmann/json.hpp>

#include "nn/model_file.h"

namespace hoidini::api {

nlohmann::json summarize_model(const nn::ModelFile& model);

}  // namespace hoidini::api
