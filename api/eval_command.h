// `hoidini eval`: the paper's Table 1 on held-out synthetic sequences (docs/eval.md). For every
// sequence of the datasets' split (the first `limit`, taken round-robin over objects; those of the
// library's held-out objects also get a table of their own) and every seed, the
// job starts from the sequence's own first frames in its own scene, with the data's object pose at
// the last output frame as the requested goal, and runs each mode; the metrics of every output
// (mean ± std over sequences and seeds) sit next to the data's own over the same frames, with
// prompt adherence (drink: the object within 15 cm of the head; pour: tilted past 60°; the named
// hand holds it) and the diversity across seeds.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dno_request.h"

namespace hoidini::api {

struct EvalRequest {
  std::string data_dir;
  std::string split = "test";
  int64_t limit = 16;                  // sequences
  std::vector<std::string> modes;      // empty: all six
  int64_t seeds = 2;                   // per sequence, 0 .. seeds-1
  int64_t frames = 115;                // output frames (at most the sequence's)
  DnoRequest dno;
  std::string model;                   // empty: default_model_path()
  std::string out_dir;                 // gets eval.json and eval.md
  std::function<void(int64_t done, int64_t total, const std::string& note)> progress;
};

struct EvalResult {
  nlohmann::json summary;  // per mode (and "data"): metric -> {mean, std, n}, adherence, diversity
  std::string table;       // eval.md: the Markdown table of docs/results.md, and the held-out objects' own
  std::vector<std::string> files;
};

// Throws Error with a one-line message on a bad request; writes DIR only at the end.
EvalResult run_eval(const EvalRequest& request);

}  // namespace hoidini::api
