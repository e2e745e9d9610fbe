// The prompt set (tests/data/prompt_set.json, docs/eval.md "Prompt set"): prompts written the way
// people write them, each with a person's labels (the steps asked, the hand, the end state) for
// the prompt checks (eval/prompt_checks.h), and named subsets (smoke, ab16, full24).
#pragma once

#include <map>
#include <string>
#include <vector>

#include "eval/prompt_checks.h"

namespace hoidini::cli {

struct PromptCase {
  std::string id;       // "<action>-<object>-<nn>"
  std::string action;   // the id's first part: the action the prompt is about
  std::string prompt, object;
  int64_t frames = 115;
  eval::PromptLabels labels;
};

struct PromptSet {
  std::vector<PromptCase> prompts;
  std::map<std::string, std::vector<std::string>> subsets;  // name -> ids
  // The cases of a subset in its order ("" or "all": every prompt), or of a comma-separated list of
  // prompt ids ("drink-mug-01,pass-box-01"). Throws Error for an unknown name or id.
  std::vector<PromptCase> select(const std::string& subset) const;
};

// Throws Error naming the file and the entry at fault.
PromptSet read_prompt_set(const std::string& path);

}  // namespace hoidini::cli
