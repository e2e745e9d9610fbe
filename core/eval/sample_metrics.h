// The evaluation of one generated sample given as normalised features: decoded with its processor
// transform, the body posed by forward kinematics and skinned whole, the contact targets built as
// phase 2 builds them (losses::contact_targets on the object template); its metrics (metrics.h),
// its physical plausibility (plausibility.h), whether an interaction happened, and with a person's
// labels of its prompt the prompt checks (prompt_checks.h); with an action classifier, the action it
// recognises and the embedding of the realism metrics (action_classifier.h).
#pragma once

#include <vector>

#include "body/body_model.h"
#include "eval/action_classifier.h"
#include "eval/metrics.h"
#include "eval/motion_view.h"
#include "eval/plausibility.h"
#include "eval/prompt_checks.h"
#include "geometry/mesh.h"
#include "geometry/scene.h"
#include "geometry/table.h"
#include "losses/object_losses.h"
#include "repr/normalizer.h"

namespace hoidini::eval {

struct SampleMetricsInput {
  const body::BodyModel* body = nullptr;
  const geometry::Scene* object = nullptr;          // the rest-frame mesh
  nn::CView<float> contact_vertices;                // [M, 3] the targets' snapping vertices (dno::LossScene's)
  const geometry::Table* table = nullptr;
  const repr::Normalizer* normalizer = nullptr;
  nn::CView<float> features;    // [F, 721] normalised
  nn::CView<float> decode_tfm;  // [4, 4]
  // The contact pairs and object pose the targets come from, [F, 60], [F, 60, 3], [F, 3, 3], [F, 3]
  // (phase 2's plan); empty: the sample's own.
  nn::CView<float> target_contacts, target_local_points, target_rot, target_trans;
  std::vector<losses::GoalPose> goals;  // one sample's; frames outside [0, F) are skipped
  nn::CView<float> reference_contacts;  // [F, 60] optional
  const ActionClassifier* classifier = nullptr;  // optional
  double fps = 20;
};

struct SampleEvaluation {
  Metrics metrics;
  Plausibility plausibility;
  CheckResult interaction;
  std::optional<PromptChecks> prompt;  // with labels
  std::optional<ActionRecognition> recognition;  // with a classifier
};

SampleEvaluation evaluate_sample(const SampleMetricsInput& in, const PromptLabels* labels = nullptr);

// What follows the metrics, for any motion (a sample, a dataset's sequence): into e, whose metrics
// the view's per-frame contact comes from, the plausibility, the interaction, the prompt checks
// with labels and the recognised action with a classifier.
void evaluate_checks(SampleEvaluation& e, const MotionView& view, const PromptLabels* labels,
                     const ActionClassifier* classifier);

}  // namespace hoidini::eval
