// A synthetic motion as a dataset sequence (data/sequence.h), with contact pairs labelled from the
// geometry as GRAB's are (spec 12.2-12.3), and its quality measured with the metric code of
// eval/metrics.h.
//
// Contacts: every hand vertex belongs to the region of its nearest anchor on the rest mesh; an anchor
// is in contact in a frame where its hand is engaged (closing on, holding or letting go of the
// object) and a vertex of its region is within contact_distance of the object's surface or inside
// it. Local points: for every frame and anchor, in contact or not, the point of the object's surface
// nearest to the posed anchor vertex, in the object's mesh frame.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "body/body_model.h"
#include "data/sequence.h"
#include "data/synth_motion.h"
#include "eval/metrics.h"
#include "eval/sample_metrics.h"
#include "geometry/scene.h"

namespace hoidini::data {

inline constexpr double kSynthContactDistance = 0.005;  // m

// Per anchor (0..59), the hand vertices nearest to it on the rest mesh.
std::array<std::vector<int32_t>, body::kAnchors> anchor_regions(const body::BodyModel& model);

struct SequenceLabels {
  std::string id, prompt, object;
};
Sequence synth_sequence(const body::BodyModel& model, const geometry::Scene& object, const SynthMotion& motion,
                        const SequenceLabels& labels);

// The metrics of a sequence of the built-in body (penetration, floating, foot skate, ...).
eval::Metrics sequence_metrics(const body::BodyModel& model, const geometry::Scene& object, const Sequence& s);
// Its whole evaluation, as a generated sample's (eval/sample_metrics.h): the metrics, plausibility,
// the interaction, with labels the prompt checks and with a classifier the recognised action.
eval::SampleEvaluation evaluate_sequence(const body::BodyModel& model, const geometry::Scene& object,
                                         const Sequence& s, const eval::PromptLabels* labels = nullptr,
                                         const eval::ActionClassifier* classifier = nullptr);

}  // namespace hoidini::data
