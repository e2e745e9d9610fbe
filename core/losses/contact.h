// Phase-2 contact term (spec 11.2 HandsContactLoss, with the targets of spec 10.3 FROM_CONTACT_PAIRS).
#pragma once

#include <cstdint>

#include "geometry/vec.h"
#include "losses/body_vertices.h"
#include "losses/common.h"

namespace hoidini::losses {

// An anchor is active where its phase-1 contact value exceeds this (th_contact_force).
inline constexpr double kContactThreshold = 0.4;

// The row of vertices [V, 3] (V > 0) nearest to p (squared distance in double; the first on ties).
int64_t nearest_vertex(const double p[3], CView<float> vertices);

// The rest-frame vertex [V, 3] nearest to the world point x of an object posed by rot [3, 3] (column
// convention, row-major) and trans [3]: nearest_vertex of R^T (x - t).
template <class R, class X>
int64_t nearest_rest_vertex(const X* x, const R* rot, const R* trans, CView<float> vertices) {
  return nearest_vertex(geometry::rest_point(rot, trans, x).data(), vertices);
}

// The world target of every anchor: its rest-frame contact point snapped to the nearest vertex of the
// object template (the 3000-face mesh), posed by the object: targets [B, F, 60, 3] from local_points
// [B, F, 60, 3], rot [B, F, 3, 3], trans [B, F, 3] and template_vertices [V, 3].
template <class T>
void contact_targets(View<T> targets, CView<T> local_points, CView<T> rot, CView<T> trans,
                     CView<float> template_vertices);

// Per hand, (mean over F x 30 anchors x xyz of ((src - target) m)^4)^(1/4), m = [contact > 0.4]
// (masked entries count as zeros in the mean), summed over the two hands; a hand without an active
// anchor adds 0. verts [B, F, n, 3] (the loss subset; src = the anchor rows), targets [B, F, 60, 3],
// contacts [B, F, 60].
template <class T>
void contact_loss(View<T> loss, View<T> d_verts, CView<T> verts, const BodyLossVertices& layout,
                  CView<T> targets, CView<T> contacts, T grad_scale);

}  // namespace hoidini::losses
