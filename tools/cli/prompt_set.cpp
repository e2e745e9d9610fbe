#include "prompt_set.h"

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>

#include "args.h"
#include "nn/check.h"

namespace hoidini::cli {

namespace {

using nlohmann::json;

template <class T>
T named(const std::optional<T>& v, const std::string& what, const std::string& where) {
  HOI_CHECK(v.has_value(), where, ": unknown ", what);
  return *v;
}

PromptCase read_case(const json& p, const std::string& where) {
  PromptCase c;
  c.id = p.at("id").get<std::string>();
  c.action = c.id.substr(0, c.id.find('-'));
  c.prompt = p.at("prompt").get<std::string>();
  c.object = p.at("object").get<std::string>();
  c.frames = p.value("frames", int64_t{115});
  const std::string at = where + " " + c.id;
  for (const json& s : p.at("steps")) {
    eval::AskedStep step;
    step.kind = named(eval::find_step(s.at("action").get<std::string>()), "action", at);
    if (s.contains("direction") && !s["direction"].is_null())
      step.direction = named(eval::find_direction(s["direction"].get<std::string>()), "direction", at);
    if (s.contains("distance_m") && !s["distance_m"].is_null()) step.distance_m = s["distance_m"].get<double>();
    c.labels.steps.push_back(step);
  }
  c.labels.hand = named(eval::find_hand(p.at("hand").get<std::string>()), "hand", at);
  c.labels.end = named(eval::find_end(p.at("end").get<std::string>()), "end", at);
  return c;
}

}  // namespace

std::vector<PromptCase> PromptSet::select(const std::string& subset) const {
  if (subset.empty() || subset == "all") return prompts;
  const auto it = subsets.find(subset);
  const bool named = it != subsets.end();
  std::vector<PromptCase> out;
  for (const std::string& id : named ? it->second : split_list(subset)) {
    const auto p = std::find_if(prompts.begin(), prompts.end(), [&](const PromptCase& c) { return c.id == id; });
    HOI_CHECK(p != prompts.end(), named ? "subset '" + subset + "' names an unknown prompt '" + id + "'"
                                        : "the prompt set has no subset or prompt '" + id + "'");
    out.push_back(*p);
  }
  return out;
}

PromptSet read_prompt_set(const std::string& path) {
  std::ifstream in(path);
  HOI_CHECK(in, path, ": cannot read the prompt set");
  PromptSet set;
  try {
    const json j = json::parse(in);
    HOI_CHECK(j.value("format", "") == "hoidini-prompt-set", path, ": not a prompt set (format)");
    for (const json& p : j.at("prompts")) set.prompts.push_back(read_case(p, path));
    if (j.contains("subsets"))
      for (const auto& [name, ids] : j["subsets"].items()) set.subsets[name] = ids.get<std::vector<std::string>>();
  } catch (const json::exception& e) {
    HOI_FAIL(path, ": ", e.what());
  }
  return set;
}

}  // namespace hoidini::cli
