// The tables of `hoidini eval` (docs/eval.md): per row (a mode, or the data) every metric's mean ±
// std over sequences and seeds (a metric an output has no value for, a contact figure without an
// interaction, is left out of its mean), the share of outputs with an interaction, that pass every
// prompt check, that are physically plausible and that keep contact, penetration and floating each
// within 5 mm, the diversity across seeds; each prompt check's share by row; and the realism metrics
// of the action classifier (eval/realism.h: recognition accuracy against the asked action, FID to
// the held-out real sequences, diversity, multimodality) over the outputs it read.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "eval/action_classifier.h"

namespace hoidini::cli {

inline constexpr size_t kEvalMetrics = 7;

// What is gathered per row of the table.
struct EvalRow {
  std::vector<std::array<std::optional<double>, kEvalMetrics>> metrics;
  std::map<std::string, std::array<int64_t, 2>> checks;  // check name -> {passed, counted}
  int64_t outputs = 0, interactions = 0, adherent = 0, plausible = 0, within_5mm = 0;
  std::vector<double> diversity;  // per sequence: the mean distance over seed pairs
  // The classifier whose readings count (its id; "" for none). Of the outputs it read
  // ("recognition"): the action asked, the one recognised, the embeddings [n, E]; the outputs
  // another classifier read (a job saved before a retrain) are only counted.
  std::string classifier;
  std::vector<std::string> asked, recognised;
  std::vector<float> embeddings;
  int64_t read_by_another = 0;
  // One output's "metrics" (api::evaluation_json: what a result file and a saved job hold) and the
  // action it was asked to do ("" when none is known).
  void add(const nlohmann::json& metrics, const std::string& asked_action = "");
};

// {metric: {mean, std, n}, interaction, adherent, plausible, within_5mm: {ok, n}, checks: {name:
// {ok, n}}, diversity_m}, and realism: {recognised, by_action: {ok, n}, fid (against `real`, null
// without), diversity, multimodality} when the classifier read any output.
nlohmann::json row_json(const EvalRow& row, const eval::RealEmbeddings* real = nullptr);
// The classifier's own figures on its held-out real sequences, as a summary's "real_held_out".
nlohmann::json real_json(const eval::RealEmbeddings& real);
// The rows' summary: "data" and each mode by name, and the floating ratio of hoidini against
// inference_only when both are there; with `real` the realism figures against it.
nlohmann::json eval_summary(const EvalRow& data, const std::vector<std::string>& modes,
                            const std::vector<EvalRow>& rows, const eval::RealEmbeddings* real = nullptr);
// "ok/n" of a {ok, n} share, "–" when n is 0.
std::string fraction(const nlohmann::json& share);
// The Markdown tables of a summary, rows in `names` order: the metrics and shares, then the checks.
std::string eval_table(const nlohmann::json& summary, const std::vector<std::string>& names);

}  // namespace hoidini::cli
