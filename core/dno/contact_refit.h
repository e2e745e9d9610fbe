// Hand-shaped contact points for phase 2 (docs/dno.md "Contact refit").
//
// The embedded model's contact points of one frame are blurred towards the object's centre, so
// their snapped targets form no layout a hand can take: with a rigidly perfect hand placement the
// anchors would still stay about 12 mm from them (docs/results.md), and the contact term stalls
// there. The refit keeps where the plan puts the hand and lets the hand's own shape say where each
// finger lands: per sample, frame and hand, the rigid motion that best carries the hand's current
// active anchors onto their snapped targets (Kabsch; translation only below 3 active anchors or for
// targets on a line), then
// each carried anchor's nearest reachable template vertex. Phase 2 anchors every refit to the
// plan's own targets, so its points cannot drift with the hand; phase 3 (grasp_refine.h) lets them
// follow it, passing no targets.
#pragma once

#include <cstdint>

#include "nn/tensor.h"

namespace hoidini::dno {

// local_points [R, 60, 3] (object rest frame) is overwritten for the active anchors (contacts
// [R, 60] above losses::kContactThreshold) of every row: anchors [R, 60, 3] are the body's anchors
// (world), snapped [R, 60, 3] the plan's snapped world targets, rot [R, 3, 3] / trans [R, 3] the
// object's pose, contact_vertices [M, 3] the reachable template vertices (LossScene). An empty
// `snapped` fits nothing: each active anchor gets its own nearest reachable vertex (phase 3).
template <class T>
void refit_contact_points(nn::View<float> local_points, nn::CView<T> anchors, nn::CView<T> snapped,
                          nn::CView<T> contacts, nn::CView<T> rot, nn::CView<T> trans,
                          nn::CView<float> contact_vertices);

}  // namespace hoidini::dno
