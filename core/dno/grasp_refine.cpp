#include "dno/grasp_refine.h"

#include <algorithm>
#include <cmath>

#include "body/skeleton.h"
#include "dno/contact_hold.h"
#include "repr/features.h"

namespace hoidini::dno {

namespace {
constexpr int64_t D = repr::kFeatureDim;
// Joints 16..51: the shoulders, elbows and wrists, then the fingers.
constexpr int kFirstRefinedJoint = 16;
static_assert(body::kJointNames[16] == "left_shoulder" && body::kJointNames[19] == "right_elbow" &&
              body::kJointNames[21] == "right_wrist" && body::kLeftHandFirstJoint == 22);
}  // namespace

void GraspRefineOptions::validate() const {
  HOI_CHECK(steps >= 0, "grasp refinement: steps must not be negative, got ", steps);
  HOI_CHECK(lr > 0 && std::isfinite(lr), "grasp refinement: lr must be positive, got ", lr);
  HOI_CHECK(warmup >= 0, "grasp refinement: warmup must not be negative, got ", warmup);
  HOI_CHECK(penetration_weight >= 0 && std::isfinite(penetration_weight),
            "grasp refinement: the penetration weight must not be negative, got ", penetration_weight);
  HOI_CHECK(refit_every >= 0, "grasp refinement: the refit interval must not be negative, got ", refit_every);
}

bool grasp_refine_column(int64_t c) {
  if (c < repr::kPoses.begin || c >= repr::kPoses.end()) return false;
  return (c - repr::kPoses.begin) / 6 >= kFirstRefinedJoint;
}

GraspRefineReport refine_grasp(diffusion::Rollout<float>& r, int64_t prefix_frames, const LossScene& scene,
                               const repr::Normalizer& normalizer, CView<float> decode_tfm,
                               LossWeights weights, const std::vector<losses::GoalPose>& goals,
                               ContactPlan& plan, const GraspRefineOptions& options,
                               const GraspRefineHooks& hooks) {
  options.validate();
  HOI_CHECK(options.steps >= 1, "grasp refinement: steps must be at least 1, got ", options.steps);
  const int64_t B = r.batch, L = r.frames, C = prefix_frames, P = L - C;
  HOI_CHECK(C >= 1 && P >= 1, "grasp refinement: ", L, " frames with a prefix of ", C);
  GraspRefineReport report;
  report.held_frames = hold_lifted_frames(plan, C, scene.object_template, scene.table);
  weights.penetration = options.penetration_weight;
  SegmentObjective<float> objective(scene, normalizer, decode_tfm, Objective::Human, weights, goals, &plan,
                                    options.refit_every, RefitTargets::NearestToHand);
  std::vector<float> x0(B * P * D);
  for (int64_t b = 0; b < B; ++b)
    std::copy_n(r.features.begin() + (b * L + C) * D, P * D, x0.begin() + b * P * D);
  std::vector<bool> refined(D);
  for (int64_t c = 0; c < D; ++c) refined[c] = grasp_refine_column(c);
  // The generated frames are one segment after the prefix (only its first C frames are read).
  diffusion::SegmentInput<float> in;
  in.start = C;
  in.history = CView<float>(r.features.data(), {B, L, D});
  std::vector<double> terms;
  const Task<float> task = [&](CView<float> x, std::vector<double>& losses, View<float> grad) {
    objective(x, in, losses, terms, grad);
    for (int64_t k = 0; k < grad.numel(); ++k)
      if (!refined[k % D]) grad.data[k] = 0;  // Adam then leaves the column exactly where it is
  };
  DnoOptions o;
  o.steps = options.steps, o.lr = options.lr, o.warmup = options.warmup;
  o.perturb_scale = 0, o.decorrelate = 0, o.diff_penalty = 0;
  DnoHooks h;
  h.cancelled = hooks.cancelled;
  if (hooks.progress) h.progress = [&](const DnoStep& s) { hooks.progress(s, terms); };
  const DnoResult<float> res = optimize<float>(CView<float>(x0.data(), {B, P, D}), task, o, h);
  for (int64_t b = 0; b < B; ++b)
    std::copy_n(res.z.begin() + b * P * D, P * D, r.features.begin() + (b * L + C) * D);
  report.refits = objective.refits();
  return report;
}

}  // namespace hoidini::dno
