#include "eval_table.h"

#include <cmath>

namespace hoidini::cli {

namespace {

using nlohmann::json;
const char* const kMetricNames[kEvalMetrics] = {"penetration_mm", "floating_mm",   "contact_distance_mm",
                                                "anchor_surface_mm", "goal_error_cm", "foot_skate_cm",
                                                "jitter"};

json mean_std(const std::vector<double>& v) {
  if (v.empty()) return {{"mean", nullptr}, {"std", nullptr}, {"n", 0}};
  double m = 0, s = 0;
  for (double x : v) m += x / double(v.size());
  for (double x : v) s += (x - m) * (x - m) / double(v.size());
  return {{"mean", m}, {"std", std::sqrt(s)}, {"n", v.size()}};
}

std::string cell(const json& ms, int digits = 1) {
  if (ms["mean"].is_null()) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f ± %.*f", digits, ms["mean"].get<double>(), digits, ms["std"].get<double>());
  return buf;
}

std::string fraction(const json& f) {
  if (f["n"].get<int64_t>() == 0) return "–";
  return std::to_string(f["ok"].get<int64_t>()) + "/" + std::to_string(f["n"].get<int64_t>());
}

}  // namespace

void EvalRow::add(const eval::Metrics& m) {
  metrics.push_back({m.penetration_mm, m.floating_mm, m.contact_distance_mm, m.anchor_surface_mm, m.goal_error_cm,
                     m.foot_skate_cm, m.jitter});
}

void EvalRow::add_adherence(const data::DatasetEntry& e, const eval::Adherence& a) {
  if (e.action == "drink") ++drink_n, drink_ok += a.head_distance_m <= 0.15;
  if (e.action == "pour") ++pour_n, pour_ok += a.max_tilt_deg > 60;
  if (e.hand == "left" || e.hand == "right") ++hand_n, hand_ok += a.carrying_hand == e.hand;
}

json row_json(const EvalRow& r) {
  json j = json::object();
  for (size_t k = 0; k < kEvalMetrics; ++k) {
    std::vector<double> v;
    for (const auto& m : r.metrics) v.push_back(m[k]);
    j[kMetricNames[k]] = mean_std(v);
  }
  const auto frac = [](int64_t ok, int64_t n) { return json{{"ok", ok}, {"n", n}}; };
  j["adherence"] = {{"drink", frac(r.drink_ok, r.drink_n)},
                    {"pour", frac(r.pour_ok, r.pour_n)},
                    {"hand", frac(r.hand_ok, r.hand_n)}};
  j["diversity_m"] = mean_std(r.diversity);
  return j;
}

json eval_summary(const EvalRow& data, const std::vector<std::string>& modes, const std::vector<EvalRow>& rows) {
  json j = {{"data", row_json(data)}};
  for (size_t m = 0; m < modes.size(); ++m) j[modes[m]] = row_json(rows[m]);
  if (j.contains("hoidini") && j.contains("inference_only") && !j["inference_only"]["floating_mm"]["mean"].is_null() &&
      j["inference_only"]["floating_mm"]["mean"].get<double>() > 0 && !j["hoidini"]["floating_mm"]["mean"].is_null())
    j["floating_ratio_hoidini_vs_inference_only"] =
        j["hoidini"]["floating_mm"]["mean"].get<double>() / j["inference_only"]["floating_mm"]["mean"].get<double>();
  return j;
}

std::string eval_table(const json& sum, const std::vector<std::string>& names) {
  std::string t =
      "| | penetration (mm) | floating (mm) | contact (mm) | anchor-surface (mm) | goal (cm) | "
      "foot skate (cm) | jitter (m/s³) | drink | pour | hand | diversity (m) |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& n : names) {
    const json& r = sum[n];
    const bool data = n == "data";
    t += "| " + n + " | " + cell(r["penetration_mm"]) + " | " + cell(r["floating_mm"]) + " | " +
         (data ? "–" : cell(r["contact_distance_mm"])) + " | " + (data ? "–" : cell(r["anchor_surface_mm"])) + " | " +
         (data ? "–" : cell(r["goal_error_cm"], 2)) + " | " + cell(r["foot_skate_cm"], 2) + " | " +
         cell(r["jitter"], 0) + " | " + fraction(r["adherence"]["drink"]) + " | " + fraction(r["adherence"]["pour"]) +
         " | " + fraction(r["adherence"]["hand"]) + " | " + cell(r["diversity_m"], 3) + " |\n";
  }
  return t;
}

}  // namespace hoidini::cli
