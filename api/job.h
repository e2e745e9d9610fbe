// A generation request resolved against the generator's model, body and library: everything the
// pipeline and the exporters of one job need (generator.cpp runs it). Internal to the job layer.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "body/body_model.h"
#include "diffusion/start_state.h"
#include "dno/pipeline.h"
#include "generation.h"
#include "generation_request.h"
#include "geometry/appearance.h"
#include "geometry/mesh.h"
#include "nn/prompt_reading.h"
#include "object_library.h"

namespace hoidini::api {

struct PreparedJob {
  nn::PromptReading prompt;  // the request's prompt read onto the model's vocabulary
  uint64_t seed = 0;  // the request's, or drawn
  int threads = 1;    // resolved: the request's, or the calling thread's OpenMP default
  const geometry::Mesh* mesh = nullptr;  // the library's or the request's (outlives the job)
  const geometry::Appearance* look = nullptr;  // the request's textured surfaces, for the GLB; null: plain
  std::string object_name;               // what the outputs call the object
  std::string object_units = "metres";
  double object_scale = 1.0;
  diffusion::SceneSpec scene;
  diffusion::StartState start;            // context_len frames
  std::vector<float> prefix, decode_tfm;  // the start replicated per sample: [K, C, 721], [K, 4, 4]
  std::vector<dno::GoalTarget> goals;
  int64_t goals_from_prompt = 0;  // the last of `goals` added for what the prompt asks (prompt_goals.h)
  dno::PipelineOptions options;
  int64_t segments = 0;
  std::vector<std::string> warnings;
};

// Checks the request (validate(), then in the model's, library's and scene's terms) and resolves
// it. Throws JobError(violations) naming every field at fault.
PreparedJob prepare_job(const GenerationRequest& request, const GenerationModel& model, const body::BodyModel& body,
                        const ObjectLibrary& objects, const RequestLimits& limits);

}  // namespace hoidini::api
