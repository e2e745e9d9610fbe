#include "eval/action_classifier.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "eval/action_features.h"
#include "nn/safetensors.h"

namespace hoidini::eval {

using json = nlohmann::json;

nn::ParamLayout action_net_layout(const nn::ActionNetConfig& config) {
  nn::ParamLayout layout;
  nn::bind_action_net(nn::Binder<float>(&layout), config);
  return layout;
}

namespace {

// The parameters, once the config is valid and they fit it (before anything binds them).
nn::ParamStore<float> checked(const nn::ActionNetConfig& config, nn::ParamStore<float> params) {
  config.validate();
  HOI_CHECK(config.in == kActionFeatures, "action classifier: ", config.in,
            " input features, the features are ", kActionFeatures);
  HOI_CHECK(params.layout() == action_net_layout(config),
            "action classifier: parameters do not fit the config");
  return params;
}

}  // namespace

ActionClassifier::ActionClassifier(nn::ActionNetConfig config, nn::ParamStore<float> params,
                                   std::vector<float> feature_mean, std::vector<float> feature_std,
                                   std::vector<std::string> classes)
    : config_(config),
      params_(checked(config, std::move(params))),
      w_(nn::bind_action_net(nn::Binder<float>(&params_), config_)),
      mean_(std::move(feature_mean)),
      std_(std::move(feature_std)),
      classes_(std::move(classes)) {
  HOI_CHECK(int64_t(mean_.size()) == config_.in && int64_t(std_.size()) == config_.in,
            "action classifier: feature mean/std must have ", config_.in, " values");
  HOI_CHECK(int64_t(classes_.size()) == config_.classes, "action classifier: ", classes_.size(),
            " class names for ", config_.classes, " classes");
  for (float& s : std_) s = std::max(s, kMinStd);
}

int64_t ActionClassifier::class_index(const std::string& name) const {
  const auto it = std::find(classes_.begin(), classes_.end(), name);
  return it == classes_.end() ? -1 : it - classes_.begin();
}

ActionRecognition ActionClassifier::recognise(const float* features, int64_t frames) const {
  const int64_t D = config_.in;
  HOI_CHECK(frames >= config_.segments, "action classifier: ", frames, " frames, at least ", config_.segments,
            " needed");
  std::vector<float> x(features, features + frames * D);
  for (const float v : x) HOI_CHECK(std::isfinite(v), "action classifier: a feature is not finite");
  for (int64_t f = 0; f < frames; ++f)
    for (int64_t k = 0; k < D; ++k) x[f * D + k] = (x[f * D + k] - mean_[k]) / std_[k];
  nn::Arena arena(size_t(4) * frames * config_.hidden * sizeof(float) + (size_t(1) << 16));
  auto tape = nn::ActionNetTape<float>::alloc(arena, frames, config_);
  nn::action_net_forward<float>(nn::CView<float>(x.data(), {frames, D}), w_, config_, tape);
  ActionRecognition r;
  r.probabilities.resize(config_.classes);
  nn::softmax<float>(tape.logits.data, config_.classes, r.probabilities.data());
  r.action = std::max_element(r.probabilities.begin(), r.probabilities.end()) - r.probabilities.begin();
  r.embedding.assign(tape.embedding.data, tape.embedding.data + config_.embed);
  r.classes = classes_;
  r.classifier = id_;
  return r;
}

void ActionClassifier::save(const std::string& path) const {
  nn::SafeTensorsWriter w;
  nn::add_params(w, params_);
  const int64_t D = config_.in, E = config_.embed;
  w.add<float>("feature_mean", nn::CView<float>(mean_.data(), {D}));
  w.add<float>("feature_std", nn::CView<float>(std_.data(), {D}));
  if (real_.stats.count > 0) {
    w.add<double>("real_mean", nn::CView<double>(real_.stats.mean.data(), {E}));
    w.add<double>("real_cov", nn::CView<double>(real_.stats.covariance.data(), {E, E}));
    w.set_metadata("held_out", json{{"sequences", real_.stats.count},
                                    {"accuracy", real_.accuracy},
                                    {"diversity", real_.diversity},
                                    {"multimodality", real_.multimodality}}
                                   .dump());
  }
  for (const auto& [k, v] : provenance_) w.set_metadata(k, v);
  w.set_metadata("kind", "action_classifier");
  w.set_metadata("config", config_.to_json());
  w.set_metadata("classes", json(classes_).dump());
  w.write(path);
}

namespace {

const std::string& meta(const nn::SafeTensorsFile& f, const std::string& key) {
  const auto it = f.metadata().find(key);
  HOI_CHECK(it != f.metadata().end(), f.origin(), ": not an action classifier file (no '", key,
            "' metadata)");
  return it->second;
}

}  // namespace

ActionClassifier ActionClassifier::load(const std::string& path) {
  const nn::SafeTensorsFile f = nn::SafeTensorsFile::read(path);
  HOI_CHECK(meta(f, "kind") == "action_classifier", path, ": kind '", meta(f, "kind"),
            "', not an action classifier");
  const nn::ActionNetConfig config = nn::ActionNetConfig::from_json(meta(f, "config"));
  std::vector<std::string> classes;
  try {
    classes = json::parse(meta(f, "classes")).get<std::vector<std::string>>();
  } catch (const json::exception& e) {
    HOI_FAIL(path, ": 'classes' is not a JSON array of names (", e.what(), ")");
  }
  nn::ParamStore<float> params(action_net_layout(config));
  nn::load_params(f, params, {"feature_", "real_"});
  ActionClassifier c(config, std::move(params), f.values<float>("feature_mean"),
                     f.values<float>("feature_std"), std::move(classes));
  if (f.find("real_mean")) {
    RealEmbeddings r;
    EmbeddingStats& s = r.stats;
    s.mean = f.values<double>("real_mean");
    s.covariance = f.values<double>("real_cov");
    HOI_CHECK(
        int64_t(s.mean.size()) == config.embed && int64_t(s.covariance.size()) == config.embed * config.embed,
        path, ": real_mean/real_cov do not fit the embedding of ", config.embed);
    try {
      const json h = json::parse(meta(f, "held_out"));
      s.count = h.at("sequences").get<int64_t>();
      r.accuracy = h.at("accuracy").get<double>();
      r.diversity = h.at("diversity").get<double>();
      r.multimodality = h.at("multimodality").get<double>();
    } catch (const json::exception& e) {
      HOI_FAIL(path, ": 'held_out' is not the expected JSON (", e.what(), ")");
    }
    HOI_CHECK(s.count > 0, path, ": 'held_out' counts ", s.count, " sequences");
    c.set_real(std::move(r));
  }
  for (const auto& [k, v] : f.metadata())
    if (k != "kind" && k != "config" && k != "classes" && k != "held_out") c.provenance()[k] = v;
  return c;
}

}  // namespace hoidini::eval
