// A finished job's outputs: the provenance every output file records (docs/generate.md#outputs) and
// each output decoded into its animation, metrics, animation JSON and GLB. Internal to the job layer.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "dno/pipeline.h"
#include "generation.h"
#include "generation_request.h"
#include "generator.h"
#include "job.h"

namespace hoidini::api {

// version, model (file name, bytes, hash), seed, threads, request (its JSON echo), scene (resolved),
// sampler, dno (the mode's options and loss weights), goals_applied, warnings.
nlohmann::json job_provenance(const GenerationRequest& request, const PreparedJob& job, const GenerationModel& model);

// Everything one output needs besides its rollout.
struct ExportContext {
  const GenerationModel* model = nullptr;
  const body::BodyModel* body = nullptr;
  const PreparedJob* job = nullptr;
  const MetricScene* metrics = nullptr;
  const std::vector<losses::GoalPose>* goals = nullptr;  // the pipeline's (dno::job_goals)
  bool goals_requested = false;
  const eval::PromptLabels* labels = nullptr;  // the request's, for the prompt checks
  // Per sample the seed its noise came from and the candidates drawn for it (the pipeline's).
  const std::vector<uint64_t>* noise_seeds = nullptr;
  const std::vector<int64_t>* candidates_tried = nullptr;
  const nlohmann::json* provenance = nullptr;
};

// Sample k of rollout r as output `name`; the contact targets of its metrics come from `plan`
// (phase 2's) when given, else from the sample itself.
SampleOutput export_output(const ExportContext& c, const diffusion::Rollout<float>& r, int64_t k, const std::string& name,
                           const dno::ContactPlan* plan);

}  // namespace hoidini::api
