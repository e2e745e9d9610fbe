// `hoidini synthesize`: the embedded profile's training set (docs/synthetic_data.md). Every fitting
// action x library object pair (data/synth_motion.h) gets `per_pair` sequences with their own seeds,
// labelled (data/synth_labels.h) and written as a dataset (data/sequence.h) with train / val / test
// splits, and the set's quality gates are measured with the metric code (eval/metrics.h).
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "body/body_model.h"
#include "object_library.h"

namespace hoidini::cli {

struct SynthesizeRequest {
  std::string out_dir;  // must not exist yet, or be empty
  int64_t per_pair = 4;
  uint64_t seed = 0;
  std::vector<std::string> objects;  // empty: the whole library
  std::vector<std::string> actions;  // empty: all eight
  double val_fraction = 0.08, test_fraction = 0.04;
  int64_t min_frames = 115;  // every sequence at least one training window long
  double knees = 1;          // data::SynthOptions::knees (1: the embedded model's data; 0: straight legs)
  bool glb = false;          // also a GLB preview per sequence (<id>.glb)
  std::function<void(int64_t done, int64_t total)> progress;
};

// The gates over the whole set (spec: penetration < 2 mm mean, floating < 5 mm, foot skate < 1 cm).
struct QualityGates {
  double max_penetration_mm = 2, max_floating_mm = 5, max_foot_skate_cm = 1;
};

struct SynthesizeResult {
  nlohmann::json summary;  // counts per action and object, the gates' values, pass / fail
  bool gates_passed = false;
};

// Checks the request, generates into a temporary folder beside out_dir and renames it into place
// when every sequence is written (nothing partial is left under out_dir). Throws Error.
// `library` gives the objects (the training ones unless request.objects names some) and `body` the body.
SynthesizeResult run_synthesize(const SynthesizeRequest& request, const body::BodyModel& body,
                                const api::ObjectLibrary& library, const QualityGates& gates = {});

}  // namespace hoidini::cli
