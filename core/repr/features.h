// The 721-value per-frame representation of spec 3 (the reference's feature string "cphoi"):
// encoding a world motion into features plus per-frame processor transforms (spec 3.2), decoding
// features back into a world motion (spec 3.3), the backward of decoding (what DNO differentiates
// through) and the root transform of a frame (spec 3.4).
//
// Conventions (DESIGN.md 4): Z up; rotations are column-vector matrices (v' = R v + t), row-major;
// 4x4 transforms are row-major [R | t; 0 0 0 1]. The reference stores the object rotation in GRAB's
// row-vector convention (spec 1), so the object 6D feature holds R_ref = R^T of our rotation R: the
// conversion happens here and nowhere else, which keeps the reference's checkpoints usable.
//
// T = float or double. Sizes are checked by element count, so e.g. joints may be [F, 52, 3] or [F, 156].
// Single-threaded on purpose: decode + backward of 215 frames take ~0.5 ms, far below a DNO step, and
// threads here would only contend with the caller's (e.g. one thread per sample).
#pragma once

#include <cstdint>

#include "body/skeleton.h"
#include "nn/arena.h"
#include "nn/tensor.h"

namespace hoidini::repr {

using nn::CView;
using nn::View;

// ---- layout (spec 3.1): human, contact pairs, object ----

struct FeatureRange {
  int64_t begin, size;
  constexpr int64_t end() const { return begin + size; }
};

inline constexpr FeatureRange kRootHeight{0, 1};             // pelvis z - ground
inline constexpr FeatureRange kRootLinVel{1, 2};             // planar velocity, heading frame
inline constexpr FeatureRange kRootRotVel{3, 1};             // yaw velocity, rad/frame
inline constexpr FeatureRange kPoses{4, body::kJoints * 6};  // 6D per joint, root without yaw
inline constexpr FeatureRange kJointPositions{316, (body::kJoints - 1) * 3};  // joints 1..51, heading frame
inline constexpr FeatureRange kLocalPoints{469, body::kAnchors * 3};  // contact points, object rest frame
inline constexpr FeatureRange kContacts{649, body::kAnchors};         // contact bits
inline constexpr FeatureRange kObjectRot6d{709, 6};                   // 6D of R_ref = R^T
inline constexpr FeatureRange kObjectTrans{715, 3};                   // world
inline constexpr FeatureRange kObjectVel{718, 3};                     // world, m/frame

inline constexpr FeatureRange kHumanPart{0, 469};
inline constexpr FeatureRange kContactPart{469, 240};
inline constexpr FeatureRange kObjectPart{709, 12};
inline constexpr int64_t kFeatureDim = 721;

static_assert(kRootLinVel.begin == kRootHeight.end() && kRootRotVel.begin == kRootLinVel.end() &&
              kPoses.begin == kRootRotVel.end() && kJointPositions.begin == kPoses.end() &&
              kHumanPart.end() == kJointPositions.end());
static_assert(kLocalPoints.begin == kContactPart.begin && kContacts.begin == kLocalPoints.end() &&
              kContactPart.end() == kContacts.end());
static_assert(kObjectRot6d.begin == kObjectPart.begin && kObjectTrans.begin == kObjectRot6d.end() &&
              kObjectVel.begin == kObjectTrans.end() && kObjectPart.end() == kObjectVel.end());
static_assert(kContactPart.begin == kHumanPart.end() && kObjectPart.begin == kContactPart.end() &&
              kFeatureDim == kObjectPart.end() && kFeatureDim == 469 + 240 + 12);

// The "vel_corr" object-translation integrator's weight of the absolute prediction (spec 3.3 step 5).
inline constexpr double kVelCorrBeta = 0.1;

// A world motion of F frames: encode's input, decode's output, and decode_backward's output
// gradients (Motion<const T>, an empty view = no gradient).
template <class T>
struct Motion {
  View<T> local_rot;     // [F, 52, 3, 3] parent-relative rotations, joint 0 = world root orientation
  View<T> trans;         // [F, 3] pelvis world position (spec 1: not SMPL-X's transl)
  View<T> joints;        // [F, 52, 3] world joint positions
  View<T> object_rot;    // [F, 3, 3] column convention: v_world = R v_rest + t
  View<T> object_trans;  // [F, 3]
  View<T> contacts;      // [F, 60]
  View<T> local_points;  // [F, 60, 3] contact locations in the object rest frame
};

// features [F, 721] (F >= 3) and, unless tfms is empty, the per-frame processor transforms
// tfms [F, 4, 4] = [Rz(heading_f) | (pelvis_xy_f, ground)] (spec 3.2). Every field of the motion is
// needed; local_rot may also be axis-angle [F, 52, 3] (told apart by element count); joints are the
// forward kinematics of (local_rot, trans), and trans must equal their pelvis.
template <class T>
void encode(View<T> features, View<T> tfms, const Motion<const T>& motion);

// Features [F, 721] (de-normalised) -> world motion (spec 3.3). tfm [4, 4], when not empty, is
// applied to the body only (the object features are world coordinates already). Empty fields of
// `out` are not computed. local_rot's joint 0 is Rg Rz(psi) Ry(beta) Rx(gamma): the integrated heading
// psi replaces the yaw of the predicted root 6D.
template <class T>
void decode(const Motion<T>& out, CView<T> features, CView<T> tfm, nn::Arena& scratch);

// The gradient of a loss on decode's outputs, d_out (empty fields contribute nothing), to the
// features: d_features [F, 721] is written. Recomputes what it needs from features and tfm.
template <class T>
void decode_backward(View<T> d_features, const Motion<const T>& d_out, CView<T> features, CView<T> tfm,
                     nn::Arena& scratch);

// The world root transform of one frame of decode's output, out [4, 4] = [root orientation | pelvis]
// (spec 3.4 tfms_root_global), computed from the features of frames 0..frame only.
template <class T>
void root_transform(View<T> out, CView<T> features, CView<T> tfm, int64_t frame);

}  // namespace hoidini::repr
