// Linear blend skinning of a BodyModel for F frames, optionally for a subset of its vertices, with
// optional SMPL-X pose blend shapes, and its backward.
//
//   v_posed = v_rest + pose_dirs . vec(L_j - I, j = 1..51)        (pose blend shapes, when enabled)
//   v       = sum_j w_j (G_j (v_posed - J_rest_j) + p_j)
// with G_j, p_j the global rotations and world joint positions of forward_kinematics (kinematics.h).
// pose_dirs' rows are vertex-major xyz, its columns joint-major 9 entries of (L_j - I) row-major.
//
// The work is spread with OpenMP over frames and vertex blocks; results do not depend on the thread
// count. Scratch buffers come from the caller's arena (reset to where it was on return).
#pragma once

#include <cstdint>
#include <vector>

#include "body/body_model.h"
#include "nn/arena.h"
#include "nn/tensor.h"

namespace hoidini::body {

using nn::CView;
using nn::View;

// The vertices to skin, in output order. Holds their rows of pose_dirs contiguously (a view into the
// model when the ids are one ascending range, else a copy), so the pose blend shapes are one GEMM per
// vertex block. The model must outlive the set and keep its data unchanged.
class SkinSet {
 public:
  // Every vertex of the model when vertex_ids is empty.
  explicit SkinSet(const BodyModel& model, std::vector<int32_t> vertex_ids = {});
  const BodyModel& model() const { return *model_; }
  const std::vector<int32_t>& vertex_ids() const { return ids_; }
  int64_t size() const { return static_cast<int64_t>(ids_.size()); }
  // [size * 3, 51 * 9] in set order; null when the model has no pose blend shapes.
  const float* pose_dirs() const;

 private:
  const BodyModel* model_;
  std::vector<int32_t> ids_;
  std::vector<float> gathered_dirs_;
  int64_t first_ = 0;  // the first id, when the ids are one ascending range
};

// verts [F, n, 3] for the set's n vertices. global_rot [F, 52, 3, 3] and joints [F, 52, 3] from
// forward kinematics. Pose blend shapes are applied when local_rot [F, 52, 3, 3] is given (the model
// must have pose_dirs); then v_posed [F, n, 3], if given, receives v_posed for the backward.
template <class T>
void skin_forward(View<T> verts, View<T> v_posed, const SkinSet& set, CView<T> global_rot, CView<T> joints,
                  CView<T> local_rot, nn::Arena& scratch);

// Gradients of verts to d_global_rot [F, 52, 3, 3] and d_joints [F, 52, 3] (each written, or skipped
// when empty) and, when local_rot is given, through the pose blend shapes to d_local_rot [F, 52, 3, 3]
// (written; the root's entries are 0; zeros when local_rot is empty). v_posed is the forward's output,
// or empty to recompute it.
template <class T>
void skin_backward(View<T> d_global_rot, View<T> d_joints, View<T> d_local_rot, CView<T> d_verts,
                   const SkinSet& set, CView<T> global_rot, CView<T> local_rot, CView<T> v_posed,
                   nn::Arena& scratch);

}  // namespace hoidini::body
