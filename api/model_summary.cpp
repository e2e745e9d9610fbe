#include "model_summary.h"

#include <map>

namespace hoidini::api {

nlohmann::json summarize_model(const nn::ModelFile& model) {
  // Parameters grouped by the first component of their name (input_process, seqTransDecoder, ...).
  std::map<std::string, int64_t> per_module;
  int64_t trainable = 0, buffers = 0;
  for (const auto& e : model.params.layout().entries()) {
    per_module[e.name.substr(0, e.name.find('.'))] += e.shape.numel();
    (e.trainable ? trainable : buffers) += e.shape.numel();
  }
  return {{"format", nn::kModelFormat},
          {"format_version", nn::kModelFormatVersion},
          {"config", nlohmann::json::parse(model.config.to_json())},
          {"vocabulary_size", model.config.compact_text.vocab.size()},
          {"parameters", {{"trainable", trainable}, {"buffers", buffers}, {"per_module", per_module}}},
          {"provenance", model.metadata}};
}

}  // namespace hoidini::api
