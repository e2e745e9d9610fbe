#include "nn/cphoi_config.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <variant>
#include <vector>

namespace hoidini::nn {

void CphoiConfig::validate() const {
  HOI_CHECK(latent_dim > 0 && layers > 0 && ff > 0 && heads > 0, "config: sizes must be positive");
  HOI_CHECK(latent_dim % heads == 0, "config: latent_dim ", latent_dim, " is not divisible by heads ", heads);
  HOI_CHECK(latent_dim % 2 == 0, "config: latent_dim must be even (sinusoidal table)");
  HOI_CHECK(n_feats > 0 && context_len >= 0 && pred_len > 0, "config: frame sizes must be positive");
  HOI_CHECK(n_points > 0, "config: n_points must be positive");
  HOI_CHECK(diffusion_steps > 0 && diffusion_steps <= pe_max_len && frames() <= pe_max_len,
            "config: diffusion_steps and frames must fit the sinusoidal table of ", pe_max_len);
  HOI_CHECK(dropout >= 0 && dropout < 1 && cond_mask_prob >= 0 && cond_mask_prob <= 1,
            "config: probabilities out of range");
  HOI_CHECK(text_encoder == "compact" || text_encoder == "external", "config: unknown text_encoder '",
            text_encoder, "' (expected compact or external)");
  if (text_encoder == "compact") {
    HOI_CHECK(compact_text.dim % compact_text.heads == 0, "config: text dim not divisible by text heads");
    HOI_CHECK(compact_text.max_len >= 2, "config: text max_len must hold [CLS] and [SEP]");
  }
}

CphoiConfig CphoiConfig::paper() {
  CphoiConfig c;
  c.text_encoder = "external";
  c.text_dim = 768;
  return c;
}

namespace {

using nlohmann::json;

// One table of (key, member) per struct serves both directions of the JSON mapping.
template <class S>
using Member = std::variant<int64_t S::*, double S::*, std::string S::*, std::vector<int64_t> S::*>;
template <class S>
struct Field {
  const char* key;
  Member<S> member;
};

const std::vector<Field<PointNetConfig>> kPointNetFields = {{"out_dim", &PointNetConfig::out_dim},
                                                            {"sa1", &PointNetConfig::sa1},
                                                            {"sa2", &PointNetConfig::sa2},
                                                            {"sa3", &PointNetConfig::sa3},
                                                            {"fp3", &PointNetConfig::fp3},
                                                            {"fp2", &PointNetConfig::fp2},
                                                            {"fp1", &PointNetConfig::fp1},
                                                            {"sa1_ratio", &PointNetConfig::sa1_ratio},
                                                            {"sa1_radius", &PointNetConfig::sa1_radius},
                                                            {"sa2_ratio", &PointNetConfig::sa2_ratio},
                                                            {"sa2_radius", &PointNetConfig::sa2_radius},
                                                            {"max_neighbors", &PointNetConfig::max_neighbors},
                                                            {"fp_k", &PointNetConfig::fp_k}};
// The vocabulary is not part of the config JSON (model files keep it under its own key).
const std::vector<Field<CompactTextConfig>> kTextFields = {
    {"dim", &CompactTextConfig::dim},         {"layers", &CompactTextConfig::layers},
    {"heads", &CompactTextConfig::heads},     {"ff", &CompactTextConfig::ff},
    {"max_len", &CompactTextConfig::max_len}, {"dropout", &CompactTextConfig::dropout},
    {"ln_eps", &CompactTextConfig::ln_eps}};
const std::vector<Field<CphoiConfig>> kFields = {{"latent_dim", &CphoiConfig::latent_dim},
                                                 {"layers", &CphoiConfig::layers},
                                                 {"heads", &CphoiConfig::heads},
                                                 {"ff", &CphoiConfig::ff},
                                                 {"n_feats", &CphoiConfig::n_feats},
                                                 {"context_len", &CphoiConfig::context_len},
                                                 {"pred_len", &CphoiConfig::pred_len},
                                                 {"n_points", &CphoiConfig::n_points},
                                                 {"diffusion_steps", &CphoiConfig::diffusion_steps},
                                                 {"nerf_freqs", &CphoiConfig::nerf_freqs},
                                                 {"pe_max_len", &CphoiConfig::pe_max_len},
                                                 {"dropout", &CphoiConfig::dropout},
                                                 {"cond_mask_prob", &CphoiConfig::cond_mask_prob},
                                                 {"text_encoder", &CphoiConfig::text_encoder},
                                                 {"text_dim", &CphoiConfig::text_dim}};

template <class S>
json fields_to_json(const S& s, const std::vector<Field<S>>& fields) {
  json j = json::object();
  for (const auto& f : fields) std::visit([&](auto m) { j[f.key] = s.*m; }, f.member);
  return j;
}

bool has_type(const json& v, const int64_t*) {
  return v.is_number_integer();
}
bool has_type(const json& v, const double*) {
  return v.is_number();
}
bool has_type(const json& v, const std::string*) {
  return v.is_string();
}
bool has_type(const json& v, const std::vector<int64_t>*) {
  return v.is_array() && std::all_of(v.begin(), v.end(), [](const json& e) { return e.is_number_integer(); });
}

// Every key is required: a config that silently fell back to defaults would build another network.
template <class S>
void fields_from_json(const json& j, S& s, const std::vector<Field<S>>& fields, const std::string& where) {
  HOI_CHECK(j.is_object(), "model config: '", where, "' is not an object");
  for (const auto& f : fields) {
    const auto it = j.find(f.key);
    HOI_CHECK(it != j.end(), "model config: missing '", where, f.key, "'");
    std::visit(
        [&](auto m) {
          HOI_CHECK(has_type(*it, &(s.*m)), "model config: '", where, f.key, "' has the wrong type");
          it->get_to(s.*m);
        },
        f.member);
  }
}

}  // namespace

std::string CphoiConfig::to_json() const {
  json j = fields_to_json(*this, kFields);
  j["pointnet"] = fields_to_json(pointnet, kPointNetFields);
  j["compact_text"] = fields_to_json(compact_text, kTextFields);
  return j.dump();
}

CphoiConfig CphoiConfig::from_json(const std::string& s) {
  json j;
  try {
    j = json::parse(s);
  } catch (const json::exception& e) {
    HOI_FAIL("model config is not valid JSON (", e.what(), ")");
  }
  HOI_CHECK(j.is_object(), "model config is not a JSON object");
  CphoiConfig c;
  fields_from_json(j, c, kFields, "");
  for (const char* key : {"pointnet", "compact_text"})
    HOI_CHECK(j.contains(key), "model config: missing '", key, "'");
  fields_from_json(j["pointnet"], c.pointnet, kPointNetFields, "pointnet.");
  fields_from_json(j["compact_text"], c.compact_text, kTextFields, "compact_text.");
  return c;
}

}  // namespace hoidini::nn
