// The table of `hoidini eval` (docs/eval.md): per row (a mode, or the data) every metric's mean ± std
// over sequences and seeds, prompt adherence counts and the diversity across seeds, as JSON and as
// the Markdown table of docs/results.md.
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "data/sequence.h"
#include "eval/adherence.h"
#include "eval/metrics.h"

namespace hoidini::cli {

inline constexpr size_t kEvalMetrics = 7;

// What is gathered per row of the table.
struct EvalRow {
  std::vector<std::array<double, kEvalMetrics>> metrics;
  int64_t drink_n = 0, drink_ok = 0, pour_n = 0, pour_ok = 0, hand_n = 0, hand_ok = 0;
  std::vector<double> diversity;  // per sequence: the mean distance over seed pairs
  void add(const eval::Metrics& m);
  // Drink: the object within 15 cm of the head; pour: tilted past 60 degrees; the named hand holds it.
  void add_adherence(const data::DatasetEntry& e, const eval::Adherence& a);
};

// {metric: {mean, std, n}, adherence: {drink, pour, hand: {ok, n}}, diversity_m}.
nlohmann::json row_json(const EvalRow& row);
// The rows' summary: "data" and each mode by name, and the floating ratio of hoidini against
// inference_only when both are there.
nlohmann::json eval_summary(const EvalRow& data, const std::vector<std::string>& modes, const std::vector<EvalRow>& rows);
// The Markdown table of a summary, rows in `names` order.
std::string eval_table(const nlohmann::json& summary, const std::vector<std::string>& names);

}  // namespace hoidini::cli
