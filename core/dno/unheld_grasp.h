// A grasp for a plan that moves the object with no hand on it (ours, embedded profile; docs/dno.md
// "Object rest"): phase 1 sometimes leaves a plan that lifts or carries the object without a single
// contact label, so phase 2 has nothing that brings a hand there and the object moves a few frames
// before a hand arrives by chance (docs/results.md). For such a sample (no label in its generated
// frames, some generated frame off the table top), the donor plan (the plain sample's, which the
// contact candidates chose for planning a contact) lends its grasp: the donor's generated frame with
// the most labels, its labels and rest-frame contact points, is copied to every moved frame, a rigid
// hold. A sample whose donor has no label either is left as it is.
#pragma once

#include <cstdint>
#include <vector>

#include "dno/objective.h"

namespace hoidini::dno {

// Edits the plan's labels and points in place; returns, per sample, whether it was given a grasp.
// The donor has the plan's batch and frames.
std::vector<uint8_t> grasp_unheld(ContactPlan& plan, int64_t prefix_frames, const ContactPlan& donor,
                                  const LossScene& scene);

}  // namespace hoidini::dno
