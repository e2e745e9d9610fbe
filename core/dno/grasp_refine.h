// Phase 3, the grasp refinement (ours, not the paper's; docs/dno.md "Grasp refinement"). After the
// merge, the arms' and fingers' joint rotations of the generated frames are optimised directly in
// feature space (not through the noise) with phase 2's human-centric losses, the plan's contact
// labels and object trajectory kept. Why: on the embedded model phase 2 leaves the hand on the
// object but in the model's own shape, which cannot reach the plan's blurred contact points without
// the object (a mug's handle in the palm) passing into the hand: contact and penetration stall
// against each other (docs/results.md). Here the contact targets follow the hand instead: every
// refit_every steps each active anchor's target becomes its own nearest reachable object vertex
// (RefitTargets::NearestToHand), and a stronger penetration weight pushes the hand out of the
// object, so the hand settles on the surface where it is. Which anchors touch, and when, stays the
// plan's, except that lifted frames without contact first take the nearest frame's grasp
// (contact_hold.h).
//
// It runs DNO's own optimiser (optimizer.h: warm-up + cosine Adam, per-sample gradient
// normalisation) on the features, without perturbation, decorrelation (the noise's regularisers) or
// a difference penalty, its gradient masked to the refined columns. The redundant joint-position
// features keep the sample's values: every consumer poses the body by forward kinematics of the
// rotations (repr::world_motion).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "diffusion/sampler.h"
#include "dno/objective.h"
#include "dno/optimizer.h"

namespace hoidini::dno {

struct GraspRefineOptions {
  int64_t steps = 0;  // 0: no phase 3 (the paper profile)
  double lr = 0.05;   // peak, in normalised feature units
  int64_t warmup = 10;
  double penetration_weight = 2;  // replaces the job's; the other weights are the job's
  int64_t refit_every = 50;       // the targets follow the hand every this many steps
  void validate() const;          // throws Error naming the bad option
};

// Whether feature column c (0..720) is one phase 3 changes: the 6D rotation of a shoulder, an
// elbow, a wrist or a finger joint (joints 16..51).
bool grasp_refine_column(int64_t column);

struct GraspRefineHooks {
  // After every step: DNO's report and the objective's unweighted terms [B * kTerms] of that step.
  std::function<void(const DnoStep&, const std::vector<double>& terms)> progress;
  std::function<bool()> cancelled;  // before every step; true throws diffusion::Cancelled
};

struct GraspRefineReport {
  int64_t held_frames = 0;  // hold_lifted_frames' fills (contact_hold.h), over all samples
  int64_t refits = 0;
};

// Refines frames [prefix_frames, r.frames) of every sample of r in place (options.steps >= 1), with
// the Human objective of `weights` (its penetration weight replaced) and `goals` towards `plan`
// (covering r's frames), which it first holds over lifted frames (hold_lifted_frames) and whose
// active points it refits to the hand every options.refit_every steps.
GraspRefineReport refine_grasp(diffusion::Rollout<float>& r, int64_t prefix_frames, const LossScene& scene,
                               const repr::Normalizer& normalizer, CView<float> decode_tfm,
                               LossWeights weights, const std::vector<losses::GoalPose>& goals,
                               ContactPlan& plan, const GraspRefineOptions& options,
                               const GraspRefineHooks& hooks = {});

}  // namespace hoidini::dno
