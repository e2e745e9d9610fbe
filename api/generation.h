// The pieces of one generation job that the generator (generator.h) is made of: the loaded model,
// the job's condition (prompt + object point clouds for K samples, encoded once into the
// cross-attention memory), the DNO options of the model's profile, and the metrics of an output.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "body/body_model.h"
#include "diffusion/sampler.h"
#include "dno/pipeline.h"
#include "generation_request.h"
#include "eval/sample_metrics.h"
#include "geometry/mesh.h"
#include "geometry/scene.h"
#include "geometry/table.h"
#include "nn/model_file.h"
#include "repr/normalizer.h"

namespace hoidini::api {

// A model file read and checked for generation (721 features, the compact text encoder); read-only
// once loaded, so concurrent jobs share it.
struct GenerationModel {
  std::string path;
  uint64_t bytes = 0, fnv1a64 = 0;
  nn::ModelFile file;
  repr::Normalizer normalizer;
  std::unique_ptr<nn::Cphoi<float>> net;
  const nn::CphoiConfig& config() const { return file.config; }
  // The embedded profile (compact text) or the paper's.
  bool embedded() const { return file.config.text_encoder == "compact"; }
};
// Throws Error with a one-line message naming the file.
std::unique_ptr<GenerationModel> load_generation_model(const std::string& path);

// The condition of one job for K samples: sample k's point cloud of the object (surface samples of
// the centred mesh, spec 12.6) from the seed, the prompt, and the memory built from them.
class JobCondition {
 public:
  JobCondition(const GenerationModel& model, const std::string& prompt, const geometry::Mesh& mesh, int64_t samples,
               uint64_t seed, double guidance);
  JobCondition(const JobCondition&) = delete;
  JobCondition& operator=(const JobCondition&) = delete;
  diffusion::CphoiSegmentModel<float>& segment_model() { return *segment_model_; }
  int64_t samples() const { return samples_; }

 private:
  int64_t samples_;
  std::vector<float> points_, normals_, tfm_;
  nn::PointNetGraph graph_;
  nn::Arena job_arena_, call_arena_;
  nn::CphoiMemory<float> mem_;
  std::unique_ptr<diffusion::CphoiSegmentModel<float>> segment_model_;
};

// The seed of a job's phase-1 object points (dno::LossScene) from the job's seed.
uint64_t loss_points_seed(uint64_t job_seed);

// The pipeline options of a mode for a model's profile, with the request's DNO options over the
// profile's defaults.
dno::PipelineOptions pipeline_options(const GenerationModel& model, dno::Mode mode,
                                      const DnoRequest& request);

// The world scene objects the metrics of a job's outputs need.
struct MetricScene {
  const body::BodyModel* body = nullptr;
  const geometry::Scene* object = nullptr;
  const dno::LossScene* losses = nullptr;  // its object template and table
  const repr::Normalizer* normalizer = nullptr;
  const eval::ActionClassifier* classifier = nullptr;  // optional: the recognised action
};

// The evaluation (eval/sample_metrics.h) of sample k of an output [B, F, 721] decoded with
// decode_tfm [4, 4]: contact targets from the plan when given (phase 2's), else the sample's own
// pairs; the goal error over `goals` (batched; the first is skipped when `requested`, see
// dno::job_goals; frames < C are skipped); the prompt checks with `labels`.
eval::SampleEvaluation output_evaluation(const MetricScene& scene, const diffusion::Rollout<float>& out, int64_t k,
                                         nn::CView<float> decode_tfm, const dno::ContactPlan* plan,
                                         const std::vector<losses::GoalPose>& goals, bool requested,
                                         int64_t context_len, const eval::PromptLabels* labels);

// The metric figures: penetration_mm, floating_mm, contact_distance_mm, anchor_surface_mm,
// goal_error_cm, foot_skate_cm, jitter and the frame counts behind them.
nlohmann::json metrics_json(const eval::Metrics& m);
// A result's "metrics" (docs/animation-json.md): metrics_json, its contact figures (penetration,
// floating, contact, anchor-surface) null when no interaction happened, then "interaction",
// "plausibility" and, with labels, "prompt_checks".
nlohmann::json evaluation_json(const eval::SampleEvaluation& e);

}  // namespace hoidini::api
