// Phase-1 terms on the object's trajectory (spec 11.1): goal poses (Similar6DoFLoss /
// Specific6DoFLoss) and the static term (KeepObjectStaticLoss). Frame indices are absolute in the
// full sequence (prefix included); rot [B, F, 3, 3] and trans [B, F, 3] hold its first F frames.
#pragma once

#include <cstdint>
#include <vector>

#include "losses/common.h"

namespace hoidini::losses {

// The clamp of the geodesic angle's cosine: arccos(clamp(c, -1 + eps, 1 - eps)).
inline constexpr double kGeodesicEps = 1e-6;
// has_contact(f) = any contact value of frame f above this (KeepObjectStaticLoss th).
inline constexpr double kStaticContactThreshold = 0.5;

// A target object pose at a set of frames, per sample.
struct GoalPose {
  std::vector<int64_t> frames;  // absolute frame indices
  std::vector<double> trans;    // [B, 3]
  std::vector<double> rot;      // [B, 3, 3] column convention; unused when location_only
  bool location_only = false;
  double weight = 1;  // relative to the phase's goal weight (the DNO objective multiplies them)
};

// The reference's default goals, "return to the start pose": the pose of frame src_frame at frames
// [0, head) and at the last `tail` frames [total_frames - tail, total_frames) of the output.
template <class T>
std::vector<GoalPose> return_to_start_goals(CView<T> rot, CView<T> trans, int64_t total_frames,
                                            int64_t src_frame = 1, int64_t head = 28, int64_t tail = 22);

// Over the goal frames M in [start_frame, F): mean over M and xyz of (t_f - t*)^2, plus (unless
// location_only) mean over M of theta(R_f, R*) = arccos(clamp((tr(R_f^T R*) - 1) / 2)). The
// translation term is the reference's mean over xyz, |dt|^2 / 3. 0 when M is empty.
template <class T>
void goal_loss(View<T> loss, View<T> d_rot, View<T> d_trans, CView<T> rot, CView<T> trans,
               const GoalPose& goal, int64_t start_frame, T grad_scale);

// The static term: the maximal runs of frames without contact (contacts [B, F, 60]), each of
// length >= 2, contribute mean |aa_f - aa_s| + mean |t_f - t_s| over the run's frames x 3 (L1, s the
// run's first frame, aa the axis-angle of R); the runs are summed, not normalised. Gradients reach
// every frame; DNO keeps those of the frames it optimises.
template <class T>
void object_static(View<T> loss, View<T> d_rot, View<T> d_trans, CView<T> rot, CView<T> trans,
                   CView<T> contacts, T grad_scale);

}  // namespace hoidini::losses
