// The second hand of a plan (ours, embedded profile; docs/dno.md "The second hand"): the embedded
// model's plans hold the object with one hand even when the prompt asks for both hands or a
// hand-over (docs/results.md, issue 16), so phase 2 never brings the other hand to it. The plan's
// hand A (the one with more labels) lends its grasp to hand B as its mirror image: each labelled
// anchor's contact point is reflected, in the object's rest frame, through the plane through the
// object's bounding-box centre whose normal is the person's right axis (taken into the object's
// frame at A's first labelled frame, so the reflected grasp is as rigid as A's), snapped to the
// nearest reachable template vertex (LossScene::contact_vertices), and given to the anchor of the
// other hand nearest the anchor's mirror image on the rest body (mirror_anchors).
//   Hands::Both   every generated frame where A has labels and B none gets B's mirror grasp too;
//   Hands::Pass   A alone before frame `pass_at - kPassOverlap`, both hands over the 2 kPassOverlap
//                 frames around it, then B alone (A's labels cleared, its latest grasp mirrored) on
//                 every later frame in which the plan holds the object (a label on, or the object
//                 off the table top). When the prompt names the hand it starts in (`named`) and that
//                 is B, the roles swap: B holds A's mirrored grasp until the overlap, A after it. A
//                 hand that lets go is released in those frames (ContactPlan::release's bit: the
//                 release term keeps it clear; object rest reads only a release of both hands).
//   Hands::Named  one hand, the one the prompt names (`named`): in every generated frame where the
//                 other hand has labels, the named one takes their mirror image (unless it has labels
//                 of its own there) and the other is cleared and released. A plan that already holds
//                 with the named hand alone is left as it is.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "body/body_model.h"
#include "body/skeleton.h"
#include "dno/objective.h"

namespace hoidini::dno {

enum class Hands { AsPlanned, Both, Pass, Named };

inline constexpr int64_t kPassOverlap = 6;  // frames on either side of the hand-over that both hands hold

// Per anchor, the other hand's anchor nearest its mirror image through the rest body's sagittal
// plane (x = 0).
std::array<int32_t, body::kAnchors> mirror_anchors(const body::BodyModel& body);

struct SecondHand {
  Hands hands = Hands::AsPlanned;
  std::array<float, 3> right{1, 0, 0};  // the person's right, world (horizontal, unit)
  int64_t pass_at = -1;                 // Hands::Pass: the output frame of the hand-over
  int named = -1;  // the hand the prompt names (0 left, 1 right; -1 none): Pass starts in it (-1: A), Named holds with it
};

// Edits sample b's generated frames [prefix_frames, frames) of the plan in place; returns, per
// sample, whether its labels were changed. A sample with no label in its generated frames is left
// as it is. Throws Error for Hands::Pass without pass_at in (prefix_frames, frames) and for
// Hands::Named without a named hand.
std::vector<uint8_t> add_second_hand(ContactPlan& plan, int64_t prefix_frames, const SecondHand& how,
                                     const LossScene& scene);

}  // namespace hoidini::dno
