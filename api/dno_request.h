// The DNO options a generate or eval request may set, their limits and their record.
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>

namespace hoidini::api {

// The DNO options a request (generate, eval) may set; unset ones are the model profile's.
struct DnoRequest {
  // DNO steps of phase 1 and phase 2 (the profile's: dno::kEmbeddedDnoSteps for the compact-text
  // embedded profile, else kPaperDnoSteps). single_phase runs phase 1's count.
  std::optional<std::array<int64_t, 2>> steps;
  // Peak learning rates of phase 1 and phase 2 (dno::kPaperDnoLr, dno::kEmbeddedDnoLr).
  std::optional<std::array<double, 2>> lr;
  double cg_scale = 2.0;  // classifier_guidance: x0_hat's step length (dno::PipelineOptions)
  // Phase 2's contact refit interval in steps, 0 for none (dno::kEmbeddedContactRefitEvery, paper 0).
  std::optional<int64_t> contact_refit;
  // Phase 3's steps, 0 for none (dno::kEmbeddedGraspRefineSteps, paper 0).
  std::optional<int64_t> grasp_refine;
  nlohmann::json to_json() const;  // unset options as null
};

// The limits of the DNO options a request may set; throws Error naming the option.
inline constexpr int64_t kMaxDnoSteps = 5000;
void check_dno_request(const DnoRequest& request);

}  // namespace hoidini::api
