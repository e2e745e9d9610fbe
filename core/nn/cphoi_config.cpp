#include "nn/cphoi_config.h"

#include <nlohmann/json.hpp>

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
}

std::string CphoiConfig::to_json() const {
  const json pn = {{"out_dim", pointnet.out_dim},     {"sa1", pointnet.sa1},
                   {"sa2", pointnet.sa2},             {"sa3", pointnet.sa3},
                   {"fp3", pointnet.fp3},             {"fp2", pointnet.fp2},
                   {"fp1", pointnet.fp1},             {"sa1_ratio", pointnet.sa1_ratio},
                   {"sa1_radius", pointnet.sa1_radius}, {"sa2_ratio", pointnet.sa2_ratio},
                   {"sa2_radius", pointnet.sa2_radius}, {"max_neighbors", pointnet.max_neighbors},
                   {"fp_k", pointnet.fp_k}};
  const json text = {{"dim", compact_text.dim},         {"layers", compact_text.layers},
                     {"heads", compact_text.heads},     {"ff", compact_text.ff},
                     {"max_len", compact_text.max_len}, {"dropout", compact_text.dropout},
                     {"ln_eps", compact_text.ln_eps}};
  const json j = {{"latent_dim", latent_dim},
                  {"layers", layers},
                  {"heads", heads},
                  {"ff", ff},
                  {"n_feats", n_feats},
                  {"context_len", context_len},
                  {"pred_len", pred_len},
                  {"n_points", n_points},
                  {"diffusion_steps", diffusion_steps},
                  {"nerf_freqs", nerf_freqs},
                  {"pe_max_len", pe_max_len},
                  {"dropout", dropout},
                  {"cond_mask_prob", cond_mask_prob},
                  {"pointnet", pn},
                  {"text_encoder", text_encoder},
                  {"compact_text", text},
                  {"text_dim", text_dim}};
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
  // Every key is required: a config that silently fell back to defaults would build another network.
  auto get = [](const json& o, const char* key, auto& out, const char* where) {
    const auto it = o.find(key);
    HOI_CHECK(it != o.end(), "model config: missing '", where, key, "'");
    try {
      it->get_to(out);
    } catch (const json::exception&) {
      HOI_FAIL("model config: '", where, key, "' has the wrong type");
    }
  };
  get(j, "latent_dim", c.latent_dim, "");
  get(j, "layers", c.layers, "");
  get(j, "heads", c.heads, "");
  get(j, "ff", c.ff, "");
  get(j, "n_feats", c.n_feats, "");
  get(j, "context_len", c.context_len, "");
  get(j, "pred_len", c.pred_len, "");
  get(j, "n_points", c.n_points, "");
  get(j, "diffusion_steps", c.diffusion_steps, "");
  get(j, "nerf_freqs", c.nerf_freqs, "");
  get(j, "pe_max_len", c.pe_max_len, "");
  get(j, "dropout", c.dropout, "");
  get(j, "cond_mask_prob", c.cond_mask_prob, "");
  get(j, "text_encoder", c.text_encoder, "");
  get(j, "text_dim", c.text_dim, "");
  const auto pit = j.find("pointnet");
  HOI_CHECK(pit != j.end() && pit->is_object(), "model config: missing 'pointnet'");
  const json& pn = *pit;
  auto& p = c.pointnet;
  get(pn, "out_dim", p.out_dim, "pointnet.");
  get(pn, "sa1", p.sa1, "pointnet.");
  get(pn, "sa2", p.sa2, "pointnet.");
  get(pn, "sa3", p.sa3, "pointnet.");
  get(pn, "fp3", p.fp3, "pointnet.");
  get(pn, "fp2", p.fp2, "pointnet.");
  get(pn, "fp1", p.fp1, "pointnet.");
  get(pn, "sa1_ratio", p.sa1_ratio, "pointnet.");
  get(pn, "sa1_radius", p.sa1_radius, "pointnet.");
  get(pn, "sa2_ratio", p.sa2_ratio, "pointnet.");
  get(pn, "sa2_radius", p.sa2_radius, "pointnet.");
  get(pn, "max_neighbors", p.max_neighbors, "pointnet.");
  get(pn, "fp_k", p.fp_k, "pointnet.");
  const auto tit = j.find("compact_text");
  HOI_CHECK(tit != j.end() && tit->is_object(), "model config: missing 'compact_text'");
  const json& t = *tit;
  auto& ct = c.compact_text;
  get(t, "dim", ct.dim, "compact_text.");
  get(t, "layers", ct.layers, "compact_text.");
  get(t, "heads", ct.heads, "compact_text.");
  get(t, "ff", ct.ff, "compact_text.");
  get(t, "max_len", ct.max_len, "compact_text.");
  get(t, "dropout", ct.dropout, "compact_text.");
  get(t, "ln_eps", ct.ln_eps, "compact_text.");
  return c;
}

}  // namespace hoidini::nn
