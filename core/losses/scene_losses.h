// Object and body against the tabletop (spec 11.1 Table, AboveTableLoss; 11.2 HoiAboveTableLoss,
// HoiSideTableLoss). d(x) is the table's signed height, "inside" its footprint test (geometry/table.h).
#pragma once

#include <cstdint>

#include "geometry/table.h"
#include "losses/body_vertices.h"
#include "losses/common.h"

namespace hoidini::losses {

// Phase 1, object vs scene (P_OS, the reference's analytic hinge rather than the paper's ray cast):
// over the object points of frames f >= start_frame, h = pen + exp(pen) - 1 with
// pen = relu(-d) [inside]; the mean over those frames x points (0 when there are none).
// points [B, F, N, 3] world (pose_points of the sampled object points).
template <class T>
void object_above_table(View<T> loss, View<T> d_points, CView<T> points, const geometry::Table& table,
                        int64_t start_frame, T grad_scale);

// Phase 2, arms and hands vs scene (P_HS): the mean over frames x `arms` vertices of the linear
// relu(-d) [inside]. verts [B, F, n, 3] in the subset's order.
template <class T>
void body_above_table(View<T> loss, View<T> d_verts, CView<T> verts, const BodyLossVertices& layout,
                      const geometry::Table& table, T grad_scale);

// Phase 2, torso vs the table's edge (side-table loss): the mean over frames x `torso` vertices of
// relu(margin - edge_distance)^2 [|d| < band] [inside], margin = band = 0.02 m: the torso may not
// reach over the edge within 2 cm of the top plane.
template <class T>
void torso_side_table(View<T> loss, View<T> d_verts, CView<T> verts, const BodyLossVertices& layout,
                      const geometry::Table& table, T grad_scale);

inline constexpr double kSideTableMargin = 0.02, kSideTableBand = 0.02;

}  // namespace hoidini::losses
