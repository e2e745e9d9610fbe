// `hoidini eval --prompts FILE` (docs/eval.md "Prompt set"): every prompt of the set (or a named
// subset) x seed x mode as a generation request in the canonical scene, with the prompt's object,
// frames and labels, run through the generator. Each job's result (its metrics with the prompt
// checks) is saved under DIR/jobs/ as it finishes, and a rerun skips the jobs already there, so an
// interrupted run loses nothing and a table can be built over several runs. The tables over every
// job of the selection go to DIR/prompts.json and DIR/prompts.md.
#pragma once

#include <string>
#include <vector>

#include "data_paths.h"
#include "generation_request.h"

namespace hoidini::cli {

struct PromptEvalOptions {
  std::string prompts, subset, out;
  int64_t seeds = 1;
  std::vector<dno::Mode> modes;
  api::DnoRequest dno;
  int threads = 0;  // 0: the default
  api::DataPaths paths;
};

// The table printed; throws Error (a bad file, an unknown subset) or api::JobError.
std::string run_prompt_eval(const PromptEvalOptions& options);

}  // namespace hoidini::cli
