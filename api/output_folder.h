// A generation result as a folder (docs/generate.md#outputs): sample_<k>.json and sample_<k>.glb per
// output, losses.csv, and run.json (the provenance, every output's metrics and the timings).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "generator.h"

namespace hoidini::api {

// Fails early, before minutes of work, when DIR cannot be made or written: Error naming DIR.
void check_output_folder(const std::string& dir);

// Writes the result into DIR (created when missing, its parent must exist), each file atomically
// and run.json last, with `timings` as its timings. When a write fails, the files written so far
// (and DIR, when this call made it) are removed and Error is thrown. An earlier run's sample files
// that this result has no output for are removed; other files are left alone. Returns the paths
// written, in order.
std::vector<std::string> write_output_folder(const std::string& dir, const GenerationResult& result,
                                             const nlohmann::json& timings);

// run.json's content: the provenance, {output, metrics} per output, and the timings.
nlohmann::json run_json(const GenerationResult& result, const nlohmann::json& timings);

}  // namespace hoidini::api
