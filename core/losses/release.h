// Release term (ours, phases 2 and 3; docs/dno.md "Release"): where the prompt asks for the object
// to be left resting at the end (put it down, back, or somewhere else), the hands let go of it:
// over the masked frames every anchor of a masked hand keeps `clearance` from the object's surface
// (a hand-over releases one hand, a put-down both). Per sample, a root mean square in metres (the
// contact term's scale),
//
//   release = sqrt((1 / N_m) sum over masked frames f and their masked anchors a of max(0, c - d_fa)^2),
//
// N_m the masked (frame, anchor) pairs (30 per masked hand and frame),
//
// d_fa the distance from the anchor to the closest surface point of the object posed by rot [B, F,
// 3, 3] and trans [B, F, 3] (the plan's: no gradient to them); an anchor inside the object adds 0
// (the penetration term pushes it out). As in penetration.h, the selection (which anchors are
// within c, and their closest points) is made by release_select in float with Embree and held fixed
// by release_loss, whose gradient -2 (c - d) (v - q) / d is then exact (the closest point is a
// minimum over the surface).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "body/skeleton.h"
#include "geometry/scene.h"
#include "losses/body_vertices.h"
#include "losses/common.h"

namespace hoidini::losses {

inline constexpr double kReleaseClearance = 0.02;  // m

// A release mask's value per frame: which hands are to be clear (bit 0 the left hand's 30 anchors,
// bit 1 the right's; 0 neither).
inline constexpr uint8_t kReleaseLeft = 1, kReleaseRight = 2, kReleaseBoth = 3;
inline uint8_t release_hand(int hand) { return hand == 0 ? kReleaseLeft : kReleaseRight; }  // 0 left, 1 right
inline uint8_t release_bit(int anchor) { return release_hand(anchor / body::kAnchorsPerHand); }

struct ReleasePoint {
  int64_t batch = 0, frame = 0;
  int32_t anchor = 0;             // 0..59
  std::array<double, 3> surface{};  // the closest surface point, world
};

// The anchors of verts [B, F, n, 3] (layout.anchors rows) of the masked hands (mask [B, F] of
// kRelease* values) that are outside the object (object: its rest frame) within `clearance`.
template <class T>
std::vector<ReleasePoint> release_select(CView<T> verts, const BodyLossVertices& layout, CView<T> rot, CView<T> trans,
                                         const geometry::Scene& object, const std::vector<uint8_t>& mask,
                                         double clearance);

// loss [B] (0 for a sample without a masked frame or a point) and d_verts (added, grad_scale times)
// of the selection made with the same mask.
template <class T>
void release_loss(View<T> loss, View<T> d_verts, CView<T> verts, const BodyLossVertices& layout,
                  const std::vector<ReleasePoint>& points, const std::vector<uint8_t>& mask, double clearance,
                  T grad_scale);

}  // namespace hoidini::losses
