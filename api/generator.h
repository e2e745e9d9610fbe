// The generator: the loaded model, body and object library (loaded once, read-only, shared by
// concurrent jobs) and one call that runs a generation request in memory (docs/generate.md):
// CPHOI sampled autoregressively with DDIM and classifier-free guidance from the request's start,
// steered by the two-phase noise optimisation or one of its baselines (core/dno/pipeline.h),
// decoded per sample into the animation JSON (docs/animation-json.md) and the GLB, with metrics.
// Writing an output folder is output_folder.h's; `hoidini generate`, `hoidini eval` and the
// service all run their jobs through Generator::run.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "animation.h"
#include "body/body_model.h"
#include "cancel_token.h"
#include "data_paths.h"
#include "dno/pipeline.h"
#include "errors.h"
#include "eval/sample_metrics.h"
#include "generation.h"
#include "generation_request.h"
#include "object_library.h"

namespace hoidini::api {

// After every step of a job: the phase's step (1-based) of its segment (0-based), and the job's
// steps so far and in all (dno::pipeline_steps: done runs 1 .. total) and its work so far and in all
// (the steps weighted by dno::step_cost: the share done and the estimates), with the step's learning
// rate and per-sample loss and unweighted terms ([samples], [samples * dno::kTerms]; empty in
// plain sampling, whose denoiser steps count too).
struct JobProgress {
  dno::Phase phase = dno::Phase::Sampling;
  int64_t segment = 0, segments = 0, step = 0, steps = 0;
  int64_t done = 0, total = 0;
  double work = 0, work_total = 0;
  double lr = 0;
  std::vector<double> loss, terms;
};

struct JobHooks {
  std::function<void(const JobProgress&)> progress;  // on the job's thread
  // Each of the job's warnings (GenerationResult::warnings), once it is prepared, before its first
  // step; on the job's thread.
  std::function<void(const std::string&)> warning;
  const CancelToken* cancel = nullptr;                // checked before every step
};

// One output of a job: sample k's result ("sample_<k>"), or with keep_phases its phase-0 and
// phase-1 outputs ("sample_<k>_phase0", "sample_<k>_phase1").
struct SampleOutput {
  std::string name;
  int64_t sample = 0;
  Animation animation;
  eval::SampleEvaluation quality;  // metrics, plausibility, interaction, prompt checks (with labels)
  nlohmann::json json;  // the animation JSON document, metrics and provenance included
  std::string glb;      // the GLB's bytes
};

struct GenerationResult {
  std::vector<SampleOutput> outputs;       // per sample: its result, then its phases (keep_phases)
  std::vector<dno::PipelineProgress> log;  // every DNO, guidance and phase-3 step (losses_csv)
  nlohmann::json provenance;  // what every output's provenance holds, less "sample" and "root_transforms"
  nlohmann::json timings;     // seconds: prepare_s, condition_s, sampling_s, phases, export_s, total_s
  std::vector<std::string> warnings;  // for people: a guessed mesh unit, options the mode ignores
};

class Generator {
 public:
  // `limits` are what run() accepts (the service passes its configured ones). With a classifier
  // every output's evaluation holds the action it recognises (eval/action_classifier.h).
  Generator(std::unique_ptr<const GenerationModel> model, body::BodyModel body, ObjectLibrary objects,
            RequestLimits limits = {}, std::unique_ptr<const eval::ActionClassifier> classifier = nullptr);
  // The model, the built-in body, the object library and, when its file is there, the action
  // classifier at `paths`. Throws Error naming the file at fault.
  static std::unique_ptr<Generator> load(const DataPaths& paths, RequestLimits limits = {});

  // Runs one request. Throws JobError: InvalidArgument with every field violation (validate()'s,
  // then the model's, the library's and the scene's: frames not above the model's start, a goal
  // inside it, an unknown library object, a start under the table, ...), Cancelled when the hooks'
  // token is set (within one step; nothing is returned), Internal for anything else. Safe to call
  // from several threads at once. The same binary, threads and request give identical outputs.
  GenerationResult run(const GenerationRequest& request, const JobHooks& hooks = {}) const;
  // The violations run() would refuse the request with, found without running it (milliseconds:
  // what a caller checks before queueing a job). Empty when the request would start.
  std::vector<FieldViolation> check(const GenerationRequest& request) const;

  const GenerationModel& model() const { return *model_; }
  const body::BodyModel& body() const { return body_; }
  const ObjectLibrary& objects() const { return objects_; }
  const eval::ActionClassifier* classifier() const { return classifier_.get(); }

 private:
  std::unique_ptr<const GenerationModel> model_;
  body::BodyModel body_;
  ObjectLibrary objects_;
  RequestLimits limits_;
  std::unique_ptr<const eval::ActionClassifier> classifier_;
};

// losses.csv: one row per logged step and sample, the terms unweighted (docs/generate.md).
std::string losses_csv(const std::vector<dno::PipelineProgress>& log);

}  // namespace hoidini::api
