#include "eval/sample_metrics.h"

#include "body/skinning.h"
#include "eval/action_features.h"
#include "losses/contact.h"
#include "repr/features.h"
#include "repr/world_motion.h"

namespace hoidini::eval {

using nn::CView;
using nn::View;

SampleEvaluation evaluate_sample(const SampleMetricsInput& in, const PromptLabels* labels) {
  HOI_CHECK(in.body && in.object && !in.contact_vertices.empty() && in.table && in.normalizer,
            "sample metrics: body, object, contact vertices, table and normaliser are required");
  HOI_CHECK(in.features.shape.rank == 2 && in.features.shape[1] == repr::kFeatureDim,
            "sample metrics: features must be [F, 721], got ", in.features.shape.str());
  const int64_t F = in.features.shape[0], J = body::kJoints, A = body::kAnchors;
  const int64_t V = in.body->num_vertices();
  const body::SkinSet all(*in.body);
  const repr::WorldMotion w = repr::world_motion(in.features, in.decode_tfm, *in.normalizer, *in.body, &all);
  std::vector<float> targets(F * A * 3);
  const bool planned = !in.target_contacts.empty();
  const CView<float> tc = planned ? in.target_contacts : CView<float>(w.contacts.data(), {F, A});
  const CView<float> tl = planned ? in.target_local_points : CView<float>(w.local_points.data(), {F, A, 3});
  const CView<float> tr = planned ? in.target_rot : CView<float>(w.object_rot.data(), {F, 3, 3});
  const CView<float> tt = planned ? in.target_trans : CView<float>(w.object_trans.data(), {F, 3});
  losses::contact_targets<float>(View<float>(targets.data(), {1, F, A, 3}), tl.reshape({1, F, A, 3}),
                                 tr.reshape({1, F, 3, 3}), tt.reshape({1, F, 3}), in.contact_vertices);
  MotionInput m;
  m.body = in.body;
  m.body_vertices = {w.vertices.data(), {F, V, 3}};
  m.joints = {w.joints.data(), {F, J, 3}};
  m.object = in.object;
  m.object_rot = {w.object_rot.data(), {F, 3, 3}};
  m.object_trans = {w.object_trans.data(), {F, 3}};
  m.table = in.table;
  m.contacts = tc;
  m.targets = {targets.data(), {F, A, 3}};
  m.goals = &in.goals;
  m.reference_contacts = in.reference_contacts;
  MetricOptions options;
  options.fps = in.fps;
  SampleEvaluation e;
  e.metrics = compute_metrics(m, options);
  const MotionView view{in.body,           F,         in.fps,    w.joints.data(), w.global_rot.data(), w.vertices.data(),
                        w.object_rot.data(), w.object_trans.data(), in.object, in.table, &e.metrics.frames};
  evaluate_checks(e, view, labels, in.classifier);
  return e;
}

void evaluate_checks(SampleEvaluation& e, const MotionView& view, const PromptLabels* labels,
                     const ActionClassifier* classifier) {
  e.plausibility = plausibility(view);
  e.interaction = interaction_check(view);
  if (labels) e.prompt = prompt_checks(view, *labels);
  if (classifier) {
    const std::vector<float> x =
        action_features(view.joints, view.object_rot, view.object_trans, view.frames, view.fps);
    e.recognition = classifier->recognise(x.data(), view.frames);
  }
}

}  // namespace hoidini::eval
