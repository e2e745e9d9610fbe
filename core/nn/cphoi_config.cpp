#include "nn/cphoi_config.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <variant>
#include <vector>

namespace hoidini::nn {

void CphoiConfig::validate() const {
  // A model file's config decides every buffer size: reject anything that would not build a network.
  HOI_CHECK(latent_dim > 0 && layers > 0 && ff > 0 && heads > 0, "config: sizes must be positive");
  HOI_CHECK(latent_dim % heads == 0, "config: latent_dim ", latent_dim, " is not divisible by heads ", heads);
  HOI_CHECK(latent_dim % 2 == 0, "config: latent_dim must be even (sinusoidal table)");
  HOI_CHECK(n_feats > 0 && context_len >= 0 && pred_len > 0, "config: frame sizes must be positive");
  HOI_CHECK(n_points > 0, "config: n_points must be positive");
  HOI_CHECK(diffusion_steps > 0, "config: diffusion_steps must be positive");
  HOI_CHECK(nerf_freqs >= 0 && nerf_freqs <= 30, "config: nerf_freqs must be in [0, 30]");
  HOI_CHECK(dropout >= 0 && dropout < 1 && cond_mask_prob >= 0 && cond_mask_prob <= 1,
            "config: probabilities out of range");
  const auto& p = pointnet;
  HOI_CHECK(p.out_dim > 0 && !p.sa1.empty() && !p.sa2.empty() && !p.sa3.empty() && !p.fp3.empty() &&
                !p.fp2.empty() && !p.fp1.empty(),
            "config: pointnet widths must be non-empty and positive");
  for (const auto* widths : {&p.sa1, &p.sa2, &p.sa3, &p.fp3, &p.fp2, &p.fp1})
    for (int64_t w : *widths) HOI_CHECK(w > 0, "config: pointnet widths must be positive");
  HOI_CHECK(p.sa1_ratio > 0 && p.sa1_ratio <= 1 && p.sa2_ratio > 0 && p.sa2_ratio <= 1,
            "config: pointnet sampling ratios must be in (0, 1]");
  HOI_CHECK(p.sa1_radius > 0 && p.sa2_radius > 0, "config: pointnet radii must be positive");
  HOI_CHECK(p.max_neighbors >= 1 && p.fp_k >= 1,
            "config: pointnet max_neighbors and fp_k must be at least 1");
  HOI_CHECK(text_encoder == "compact" || text_encoder == "external", "config: unknown text_encoder '",
            text_encoder, "' (expected compact or external)");
  if (text_encoder == "compact") {
    const auto& t = compact_text;
    HOI_CHECK(t.dim > 0 && t.heads > 0 && t.layers >= 0 && t.ff > 0,
              "config: text encoder sizes must be positive");
    HOI_CHECK(t.dim % t.heads == 0, "config: text dim not divisible by text heads");
    HOI_CHECK(t.max_len >= 2, "config: text max_len must hold [CLS] and [SEP]");
    HOI_CHECK(t.dropout >= 0 && t.dropout < 1 && t.ln_eps > 0, "config: text dropout or ln_eps out of range");
  } else {
    HOI_CHECK(text_dim > 0, "config: text_dim must be positive");
  }
}

TransformerDims CphoiConfig::decoder_dims() const {
  return {latent_dim, heads, ff, dropout, 1e-5};
}

int64_t CphoiConfig::pe_rows() const {
  return std::max(frames(), diffusion_steps);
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
