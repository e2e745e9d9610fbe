#include "eval_table.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "eval/realism.h"

namespace hoidini::cli {

namespace {

using nlohmann::json;
const char* const kMetricNames[kEvalMetrics] = {"penetration_mm", "floating_mm",   "contact_distance_mm",
                                                "anchor_surface_mm", "goal_error_cm", "foot_skate_cm",
                                                "jitter"};
constexpr double kWithin = 5;  // mm: the per-job bar of contact, penetration and floating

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

json frac(int64_t ok, int64_t n) {
  return {{"ok", ok}, {"n", n}};
}

}  // namespace

std::string fraction(const json& f) {
  if (f["n"].get<int64_t>() == 0) return "–";
  return std::to_string(f["ok"].get<int64_t>()) + "/" + std::to_string(f["n"].get<int64_t>());
}

void EvalRow::add(const json& m, const std::string& asked_action) {
  const bool read = !classifier.empty() && m.contains("recognition");
  if (read && m["recognition"].value("classifier", "") != classifier) ++read_by_another;
  if (read && !asked_action.empty() && m["recognition"].value("classifier", "") == classifier) {
    asked.push_back(asked_action);
    recognised.push_back(m["recognition"]["action"].get<std::string>());
    for (const json& v : m["recognition"]["embedding"]) embeddings.push_back(v.get<float>());
  }
  std::array<std::optional<double>, kEvalMetrics> values;
  for (size_t k = 0; k < kEvalMetrics; ++k)  // null: a contact figure without an interaction
    if (m[kMetricNames[k]].is_number()) values[k] = m[kMetricNames[k]].get<double>();
  metrics.push_back(values);
  ++outputs;
  const bool contact = m["interaction"].get<bool>();
  interactions += contact;
  plausible += m["plausibility"]["passed"].get<bool>();
  within_5mm += contact && *values[3] <= kWithin && *values[0] <= kWithin && *values[1] <= kWithin;
  if (!m.contains("prompt_checks")) return;
  adherent += m["prompt_checks"]["passed"].get<bool>();
  for (const json& c : m["prompt_checks"]["checks"]) {
    std::array<int64_t, 2>& n = checks[c["name"].get<std::string>()];
    n[0] += c["passed"].get<bool>(), ++n[1];
  }
}

namespace {

json realism_json(const EvalRow& r, const eval::RealEmbeddings* real) {
  const int64_t n = int64_t(r.asked.size()), E = n ? int64_t(r.embeddings.size()) / n : 0;
  json by = json::object();
  std::vector<std::string> names;
  std::vector<int64_t> labels;
  int64_t ok = 0;
  for (int64_t i = 0; i < n; ++i) {
    const bool hit = r.asked[i] == r.recognised[i];
    ok += hit;
    if (!by.contains(r.asked[i])) by[r.asked[i]] = frac(0, 0);
    by[r.asked[i]]["ok"] = by[r.asked[i]]["ok"].get<int64_t>() + hit;
    by[r.asked[i]]["n"] = by[r.asked[i]]["n"].get<int64_t>() + 1;
    const auto it = std::find(names.begin(), names.end(), r.asked[i]);
    labels.push_back(it - names.begin());
    if (it == names.end()) names.push_back(r.asked[i]);
  }
  const bool fid = real && real->stats.count > 0 && n >= 2 && int64_t(real->stats.mean.size()) == E;
  return {{"recognised", frac(ok, n)},
          {"by_action", by},
          {"fid", fid ? json(eval::frechet_distance(eval::embedding_stats(r.embeddings, n, E), real->stats))
                      : json(nullptr)},
          {"diversity", eval::mean_pair_distance(r.embeddings, n, E)},
          {"multimodality", eval::multimodality(r.embeddings, labels, E)},
          {"read_by_another_classifier", r.read_by_another}};
}

}  // namespace

json real_json(const eval::RealEmbeddings& real) {
  return {{"sequences", real.stats.count},
          {"accuracy", real.accuracy},
          {"diversity", real.diversity},
          {"multimodality", real.multimodality}};
}

json row_json(const EvalRow& r, const eval::RealEmbeddings* real) {
  json j = json::object();
  for (size_t k = 0; k < kEvalMetrics; ++k) {
    std::vector<double> v;
    for (const auto& m : r.metrics)
      if (m[k]) v.push_back(*m[k]);
    j[kMetricNames[k]] = mean_std(v);
  }
  j["interaction"] = frac(r.interactions, r.outputs);
  j["adherent"] = frac(r.adherent, r.checks.empty() ? 0 : r.outputs);
  j["plausible"] = frac(r.plausible, r.outputs);
  j["within_5mm"] = frac(r.within_5mm, r.outputs);
  json checks = json::object();
  for (const auto& [name, n] : r.checks) checks[name] = frac(n[0], n[1]);
  j["checks"] = checks;
  j["diversity_m"] = mean_std(r.diversity);
  if (!r.asked.empty()) j["realism"] = realism_json(r, real);
  return j;
}

json eval_summary(const EvalRow& data, const std::vector<std::string>& modes,
                  const std::vector<EvalRow>& rows, const eval::RealEmbeddings* real) {
  json j = {{"data", row_json(data, real)}};
  for (size_t m = 0; m < modes.size(); ++m) j[modes[m]] = row_json(rows[m], real);
  if (real && real->stats.count > 0) j["real_held_out"] = real_json(*real);
  if (j.contains("hoidini") && j.contains("inference_only") && !j["inference_only"]["floating_mm"]["mean"].is_null() &&
      j["inference_only"]["floating_mm"]["mean"].get<double>() > 0 && !j["hoidini"]["floating_mm"]["mean"].is_null())
    j["floating_ratio_hoidini_vs_inference_only"] =
        j["hoidini"]["floating_mm"]["mean"].get<double>() / j["inference_only"]["floating_mm"]["mean"].get<double>();
  return j;
}

namespace {

std::string number(const json& v, int digits) {
  if (!v.is_number()) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v.get<double>());
  return buf;
}

// The realism rows (those the classifier read), and the classifier's held-out real sequences.
std::string realism_table(const json& sum, const std::vector<std::string>& names) {
  std::string t;
  for (const std::string& n : names) {
    if (!sum[n].contains("realism")) continue;
    const json& r = sum[n]["realism"];
    t += "| " + n + " | " + fraction(r["recognised"]) + " | " + number(r["fid"], 2) + " | " +
         number(r["diversity"], 2) + " | " + number(r["multimodality"], 2) + " |\n";
  }
  if (t.empty()) return t;
  if (sum.contains("real_held_out")) {
    const json& h = sum["real_held_out"];
    t += "| held-out real (" + std::to_string(h["sequences"].get<int64_t>()) + ") | " +
         number(h["accuracy"], 3) + " | 0 | " + number(h["diversity"], 2) + " | " +
         number(h["multimodality"], 2) + " |\n";
  }
  return "\nRealism (the action classifier, docs/eval.md \"Realism\"):\n\n"
         "| | recognised as asked (IRA) | FID | diversity | multimodality |\n|---|---|---|---|---|\n" +
         t;
}

}  // namespace

std::string eval_table(const json& sum, const std::vector<std::string>& names) {
  std::string t =
      "| | penetration (mm) | floating (mm) | contact (mm) | anchor-surface (mm) | goal (cm) | "
      "foot skate (cm) | jitter (m/s³) | interaction | adherent | plausible | ≤ 5 mm | diversity (m) |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::set<std::string> checks;
  for (const std::string& n : names) {
    const json& r = sum[n];
    const bool data = n == "data";
    t += "| " + n + " | " + cell(r["penetration_mm"]) + " | " + cell(r["floating_mm"]) + " | " +
         (data ? "–" : cell(r["contact_distance_mm"])) + " | " + (data ? "–" : cell(r["anchor_surface_mm"])) + " | " +
         (data ? "–" : cell(r["goal_error_cm"], 2)) + " | " + cell(r["foot_skate_cm"], 2) + " | " +
         cell(r["jitter"], 0) + " | " + fraction(r["interaction"]) + " | " + fraction(r["adherent"]) + " | " +
         fraction(r["plausible"]) + " | " + fraction(r["within_5mm"]) + " | " + cell(r["diversity_m"], 3) + " |\n";
    for (const auto& [name, v] : r["checks"].items()) checks.insert(name);
  }
  t += realism_table(sum, names);
  if (checks.empty()) return t;
  t += "\nPrompt checks (outputs that pass / outputs checked):\n\n|";
  for (const std::string& c : checks) t += " | " + c;
  t += " |\n|---";
  for (size_t i = 0; i < checks.size(); ++i) t += "|---";
  t += "|\n";
  for (const std::string& n : names) {
    t += "| " + n;
    for (const std::string& c : checks) t += " | " + (sum[n]["checks"].contains(c) ? fraction(sum[n]["checks"][c]) : "–");
    t += " |\n";
  }
  return t;
}

}  // namespace hoidini::cli
