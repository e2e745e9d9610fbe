// Conventions shared by every DNO loss term (spec 11), and the rigid posing of object points.
//
// A term is a function of world-space quantities of B independent samples: object rotations
// [B, F, 3, 3] (column convention, v_world = R v + t, row-major) and translations [B, F, 3], object
// points [B, F, N, 3], body vertices [B, F, n, 3] (body_vertices.h's subset) or joints [B, F, 52, 3].
// It writes the per-sample value loss [B] and, for every gradient view that is not empty, ADDS
// grad_scale * d loss_b / d input to it, so that the weighted terms of a phase accumulate into one
// buffer (the weights are the caller's: spec 11.1-11.2 list the reference's). Inputs that are
// selections (contact values, masks, targets) get no gradient. T = float or double.
//
// Non-smooth choices are constants of the backward, as in the reference: hinge masks, footprint
// tests, contact masks, the floor's arg-min, and the penetration term's inside points and closest
// surface points (penetration.h freezes those explicitly, so gradient checks can hold them fixed).
#pragma once

#include <cstdint>
#include <initializer_list>

#include "nn/tensor.h"

namespace hoidini::losses {

using nn::CView;
using nn::View;

// out [B, F, N, 3] = R_bf p_n + t_bf for rest points [N, 3].
template <class T>
void pose_points(View<T> out, CView<T> rot, CView<T> trans, CView<T> rest_points);
// Adds the gradient of the posed points to d_rot [B, F, 3, 3] and d_trans [B, F, 3] (either may be
// empty): dR += sum_n g_n p_n^T, dt += sum_n g_n.
template <class T>
void pose_points_backward(View<T> d_rot, View<T> d_trans, CView<T> d_points, CView<T> rest_points);

// The [B, F, ...] leading sizes of a view, checked against an expected trailing shape.
struct BatchFrames {
  int64_t batch = 0, frames = 0;
};
BatchFrames batch_frames(const nn::Shape& s, std::initializer_list<int64_t> trailing, const char* what);

}  // namespace hoidini::losses
