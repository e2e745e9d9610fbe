// Ours (docs/decisions.md "The object out of the legs and torso"): the object kept out of the body
// but for the arms and hands. The hand penetration term (penetration.h) sees only the hands; a can held low
// was poured 38 mm into the thigh with every term satisfied. The legs and torso are closed but not separable
// meshes, so the term uses capsules that lie inside them: each capsule is rigid with one bone, fitted once to
// the rest vertices that bone dominates, and its radius is a low quantile of their distances to its axis (a
// point inside a capsule is inside the body; the converse need not hold, so the term never pushes away an
// object that only touches).
//
// Per sample, frame and capsule, over the object points x inside it (d(x) < r, d the distance to the
// capsule's axis segment): the mean of r - d(x) (m), summed over the capsules; the value is the mean
// over frames (0 without inside points). The inside sets are constants of the backward, as the hand
// penetration term's.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "body/body_model.h"
#include "losses/common.h"

namespace hoidini::losses {

// A capsule rigid with bone `joint`: the segment a-b (rest space, m) and its radius (m).
struct BodyCapsule {
  int32_t joint = 0;
  std::array<double, 3> a{}, b{};
  double radius = 0;
};

// The joints whose capsules the term uses: pelvis, spine1-3, hips, knees, neck and head (not the
// arms and hands: they hold; not the feet: the object never reaches them resting).
inline constexpr std::array<int, 10> kCapsuleJoints = {0, 3, 6, 9, 1, 2, 4, 5, 12, 15};
inline constexpr double kCapsuleRadiusQuantile = 0.25;  // of a slice's vertices' distances to the axis
inline constexpr int kCapsuleSlices = 6;                // along the axis, between the ends
// A round part's spheres (docs/decisions.md "The object out of the face"): centres on a grid of
// kSphereGrid (m), radii kSphereClearance (m) short of the body's surface and at least
// kSphereMinRadius (m), up to kMaxSpheres of them, chosen to come within kSphereCover (m) of the
// part's vertices.
inline constexpr double kSphereGrid = 0.01, kSphereClearance = 0.002, kSphereMinRadius = 0.02,
                        kSphereCover = 0.01;
inline constexpr int kMaxSpheres = 8;

// The capsules of a validated model: per joint of kCapsuleJoints, the principal axis of the rest
// vertices it dominates through their mean, its ends at their 5th and 95th percentile projections
// drawn in by the radius (a sphere when they cross), the radius the smallest slice's quantile. A
// round part (the sphere about the vertices' mean through the nearest of them holds more: the
// head) gets spheres instead (kMaxSpheres above). Joints with fewer than 20 vertices are skipped.
std::vector<BodyCapsule> body_capsules(const body::BodyModel& model);

// joints [B, F, 52, 3] and global rotations [B, F, 52, 9] (forward kinematics), rest_joints
// [52, 3], object points [B, F, N, 3] world. Adds the gradient to d_joints, d_grot and d_points
// (each may be empty).
template <class T>
void object_in_body(View<T> loss, View<T> d_joints, View<T> d_grot, View<T> d_points, CView<T> joints,
                    CView<T> grot, CView<float> rest_joints, CView<T> points,
                    const std::vector<BodyCapsule>& capsules, T grad_scale);

}  // namespace hoidini::losses
