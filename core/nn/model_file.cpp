#include "nn/model_file.h"

#include <nlohmann/json.hpp>

#include "nn/cphoi.h"

namespace hoidini::nn {

ModelFile read_model(const std::string& path) {
  SafeTensorsFile f = SafeTensorsFile::read(path);
  const auto& meta = f.metadata();
  auto get = [&](const char* key) -> const std::string& {
    const auto it = meta.find(key);
    HOI_CHECK(it != meta.end(), path, ": not a CPHOI model file (metadata '", key, "' is missing)");
    return it->second;
  };
  HOI_CHECK(get("format") == kModelFormat, path, ": format is '", get("format"), "', expected '",
            kModelFormat, "'");
  HOI_CHECK(get("format_version") == std::to_string(kModelFormatVersion), path, ": format version ",
            get("format_version"), " is not supported (this build reads ", kModelFormatVersion, ")");
  CphoiConfig cfg;
  try {
    cfg = CphoiConfig::from_json(get("config"));
    if (cfg.text_encoder == "compact") {
      const auto vocab = nlohmann::json::parse(get("vocab"));
      HOI_CHECK(vocab.is_array(), "vocab is not a JSON array");
      for (const auto& w : vocab) {
        HOI_CHECK(w.is_string(), "vocab entries must be strings");
        cfg.compact_text.vocab.push_back(w.get<std::string>());
      }
    }
    cfg.validate();
  } catch (const nlohmann::json::exception& e) {
    HOI_FAIL(path, ": vocab metadata is not valid JSON (", e.what(), ")");
  } catch (const Error& e) {
    HOI_FAIL(path, ": ", e.what());
  }
  ParamStore<float> params(cphoi_layout(cfg));
  load_params(f, params, kNonParameterPrefixes);
  std::map<std::string, std::string> provenance;
  for (const auto& [k, v] : meta)
    if (k != "format" && k != "format_version" && k != "config" && k != "vocab") provenance[k] = v;
  return {std::move(cfg), std::move(params), std::move(provenance), std::move(f)};
}

void write_model(const std::string& path, const CphoiConfig& cfg, const ParamStore<float>& params,
                 const std::map<std::string, std::string>& provenance, SafeTensorsWriter writer) {
  cfg.validate();
  HOI_CHECK(params.layout() == cphoi_layout(cfg),
            "write_model: the parameters do not have the config's layout");
  for (const auto& [k, v] : provenance) writer.set_metadata(k, v);
  writer.set_metadata("format", kModelFormat);
  writer.set_metadata("format_version", std::to_string(kModelFormatVersion));
  writer.set_metadata("config", cfg.to_json());
  if (cfg.text_encoder == "compact")
    writer.set_metadata("vocab", nlohmann::json(cfg.compact_text.vocab).dump());
  add_params(writer, params);
  writer.write(path);
}

}  // namespace hoidini::nn
