// Phase-2 terms on joint trajectories (spec 11.2 JointsJitterLoss, FootSkateLoss; the paper's OMOMO
// FeetFloorContact). joints [B, F, 52, 3] world, from forward kinematics (DNO passes the segment plus
// its previous frame, 101 frames).
#pragma once

#include <cstdint>

#include "losses/common.h"

namespace hoidini::losses {

inline constexpr double kJitterThreshold = 0.01;    // m/s^3: smaller jerk magnitudes count as 0
inline constexpr double kFootContactHeight = 0.02;  // m above the foot's lowest point: planted
inline constexpr double kFeetFloorHeight = 0.02;    // h of FeetFloorContact
inline constexpr double kFootPlantHeight = 0.025;   // m above the ankle's lowest point: planted (foot_plant)

// jerk = (x_{f+3} - 3 x_{f+2} + 3 x_{f+1} - x_f) fps^3 for the F - 3 windows; per (window, joint)
// the magnitude |jerk|, set to 0 below kJitterThreshold; the value is sqrt(mean of magnitude^2)
// (0 when F < 4).
template <class T>
void joint_jitter(View<T> loss, View<T> d_joints, CView<T> joints, double fps, T grad_scale);

// For each foot joint (left_foot, right_foot) the floor is its lowest z over the F frames; a frame
// is planted when z - floor < kFootContactHeight. The value is the mean of |xy_{f+1} - xy_f| (L1,
// per component) over the frame pairs with both frames planted, the two feet and x, y (0 without
// such a pair). The planted masks get no gradient.
template <class T>
void foot_skate(View<T> loss, View<T> d_joints, CView<T> joints, T grad_scale);

// Ours (docs/decisions.md "Planted feet"): for each ankle (left_ankle, right_ankle) the floor is its
// lowest z over the F frames; a planted stretch is a run of consecutive frames within
// kFootPlantHeight of it. The value is the RMS, over the planted frames of both ankles, of the
// horizontal distance from the stretch's mean xy (m; 0 without a stretch of two frames). A foot that
// glides spreads its stretch; a step ends one stretch and begins another, so it costs nothing. The
// stretches get no gradient.
template <class T>
void foot_plant(View<T> loss, View<T> d_joints, CView<T> joints, T grad_scale);

// The paper's feet-floor contact (appendix, after CHOIS): per frame the supporting foot is the lower
// of the two toe joints (left_foot, right_foot); the value is the mean over frames of
// (min(z_l, z_r) - h)^2, h = kFeetFloorHeight (the paper's |.|_2 of that deviation, squared and
// averaged over frames).
template <class T>
void feet_floor_contact(View<T> loss, View<T> d_joints, CView<T> joints, T grad_scale);

}  // namespace hoidini::losses
