// The action classifier of the paper's realism metrics (its Table 1, after IMoS): trained on the
// synthetic data's eight actions (train/action_trainer.h), it reads a motion's action features
// (action_features.h) through the network of nn/action_net.h and gives the recognised action, its
// probabilities and the embedding that FID, diversity and multimodality are measured in
// (realism.h). The file also keeps the embedding statistics of the held-out real sequences it was
// measured on (the "ground truth" of FID) and their recognition accuracy.
//
// File (safetensors): the network's parameters under their names, feature_mean and feature_std
// [183], real_mean [E], real_cov [E, E]; metadata kind "action_classifier", config (ActionNetConfig
// JSON), classes (JSON array of names), held_out (JSON: sequences, accuracy, diversity,
// multimodality) and provenance (body, data_fingerprint, steps, ...). docs/file-formats.md.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "eval/realism.h"
#include "nn/action_net.h"
#include "nn/param_store.h"

namespace hoidini::eval {

struct ActionRecognition {
  std::string classifier;            // the classifier's id (ActionClassifier::id)
  int64_t action = -1;               // index into classes
  std::vector<std::string> classes;  // the classifier's names
  std::vector<float> probabilities;  // [classes]
  std::vector<float> embedding;      // [E]
  const std::string& name() const { return classes.at(action); }
};

// The held-out real sequences' embeddings, summarised.
struct RealEmbeddings {
  EmbeddingStats stats;                     // count 0: none (the file holds no held-out statistics)
  double accuracy = 0;                      // share of them recognised as their own action
  double diversity = 0, multimodality = 0;  // realism.h's, over them
};

class ActionClassifier {
 public:
  // feature_mean/std [in]; the std is floored at kMinStd.
  ActionClassifier(nn::ActionNetConfig config, nn::ParamStore<float> params, std::vector<float> feature_mean,
                   std::vector<float> feature_std, std::vector<std::string> classes);
  // Throws Error naming the file and what is wrong with it.
  static ActionClassifier load(const std::string& path);
  // Moves keep the parameter buffer (and so the bound network); copies would not.
  ActionClassifier(ActionClassifier&&) noexcept = default;
  ActionClassifier& operator=(ActionClassifier&&) noexcept = default;
  ActionClassifier(const ActionClassifier&) = delete;
  ActionClassifier& operator=(const ActionClassifier&) = delete;
  // Atomic (a temporary file renamed into place).
  void save(const std::string& path) const;

  // features [F, in] as action_features gives them (not normalised), F >= config().segments, all
  // finite (else Error). Safe to call from several threads at once.
  ActionRecognition recognise(const float* features, int64_t frames) const;
  // The class index of a name, -1 when none.
  int64_t class_index(const std::string& name) const;

  const nn::ActionNetConfig& config() const { return config_; }
  const std::vector<std::string>& classes() const { return classes_; }
  const nn::ParamStore<float>& params() const { return params_; }
  const std::vector<float>& feature_mean() const { return mean_; }
  const std::vector<float>& feature_std() const { return std_; }
  const RealEmbeddings& real() const { return real_; }
  void set_real(RealEmbeddings r) { real_ = std::move(r); }
  // What tells this classifier's readings from another's (the job layer sets its file's hash);
  // every recognition carries it.
  const std::string& id() const { return id_; }
  void set_id(std::string id) { id_ = std::move(id); }
  // Free provenance written as metadata (body, data_fingerprint, steps, ...).
  std::map<std::string, std::string>& provenance() { return provenance_; }
  const std::map<std::string, std::string>& provenance() const { return provenance_; }

  static constexpr float kMinStd = 1e-2f;

 private:
  nn::ActionNetConfig config_;
  nn::ParamStore<float> params_;
  nn::ActionNetW<float> w_;  // views into params_
  std::vector<float> mean_, std_;
  std::vector<std::string> classes_;
  RealEmbeddings real_;
  std::map<std::string, std::string> provenance_;
  std::string id_;
};

// The layout of a config's network.
nn::ParamLayout action_net_layout(const nn::ActionNetConfig& config);

}  // namespace hoidini::eval
