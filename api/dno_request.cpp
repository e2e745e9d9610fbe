#include "dno_request.h"

#include <cmath>

#include "nn/check.h"

namespace hoidini::api {

nlohmann::json DnoRequest::to_json() const {
  using nlohmann::json;
  return {{"dno_steps", steps ? json(*steps) : json(nullptr)},
          {"dno_lr", lr ? json(*lr) : json(nullptr)},
          {"cg_scale", cg_scale},
          {"contact_refit", contact_refit ? json(*contact_refit) : json(nullptr)},
          {"grasp_refine", grasp_refine ? json(*grasp_refine) : json(nullptr)}};
}

void check_dno_request(const DnoRequest& r) {
  if (r.steps)
    for (int64_t n : *r.steps)
      HOI_CHECK(n >= 1 && n <= kMaxDnoSteps, "--dno-steps: each count must be in [1, ", kMaxDnoSteps,
                "], got ", n);
  if (r.lr)
    for (double x : *r.lr)
      HOI_CHECK(std::isfinite(x) && x > 0 && x <= 10, "--dno-lr: each rate must be in (0, 10], got ", x);
  HOI_CHECK(std::isfinite(r.cg_scale) && r.cg_scale >= 0 && r.cg_scale <= 100,
            "--cg-scale must be in [0, 100], got ", r.cg_scale);
  if (r.contact_refit)
    HOI_CHECK(*r.contact_refit >= 0 && *r.contact_refit <= kMaxDnoSteps, "--contact-refit must be in [0, ",
              kMaxDnoSteps, "], got ", *r.contact_refit);
  if (r.grasp_refine)
    HOI_CHECK(*r.grasp_refine >= 0 && *r.grasp_refine <= kMaxDnoSteps, "--grasp-refine must be in [0, ",
              kMaxDnoSteps, "], got ", *r.grasp_refine);
}

}  // namespace hoidini::api
