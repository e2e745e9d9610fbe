// Training windows cut from world-space sequences, and the augmentations of spec 7.2 applied before
// the features are computed:
//   - the window sampler: a sequence chosen with probability proportional to its number of windows,
//     then a uniform start (together: every window of the split equally likely);
//   - the xy-plane augmentation: yaw about world z and a planar shift applied to the world motion
//     (root orientation, pelvis, joints, object pose), after which the window is re-encoded. The
//     object rotation is composed as R' = Q R (spec 16.1 fixed; the reference's Q^T R rotates the
//     object inconsistently with the body);
//   - the point-cloud augmentation: a z-rotation of the points AND their normals (spec 16.7 fixed)
//     and a uniform jitter of the points.
#pragma once

#include <cstdint>
#include <vector>

#include "data/sequence.h"
#include "nn/rng.h"
#include "repr/features.h"

namespace hoidini::data {

class WindowSampler {
 public:
  struct Pick {
    int64_t sequence = 0, start = 0;
  };
  // frames: each sequence's length; sequences shorter than `length` have no window. Throws Error when
  // no sequence has one.
  WindowSampler(const std::vector<int64_t>& frames, int64_t length);

  // One uniform draw over all windows (a sequence weighted by its window count, then its start).
  Pick sample(nn::Rng& rng) const;
  int64_t length() const { return length_; }
  int64_t total() const { return end_.back(); }
  int64_t windows(int64_t sequence) const;  // frames - length + 1, or 0

 private:
  int64_t length_;
  std::vector<int64_t> end_;  // cumulative window counts
};

// v' = Rz(yaw) v + (shift_x, shift_y, 0) on world positions; rotations R' = Rz(yaw) R.
struct PlaneTransform {
  double yaw = 0, shift_x = 0, shift_y = 0;
};

struct PlaneAugmentOptions {
  double prob = 0.5;       // augment_xy_plane_prob
  double max_shift = 2.0;  // shift ~ U[-max_shift, max_shift]^2 (m)
};

// With probability prob: yaw ~ U[0, 2 pi), shift ~ U[-max_shift, max_shift]^2; else the identity.
// Always draws the same number of values, so later draws of `rng` do not depend on the outcome.
PlaneTransform draw_plane_transform(nn::Rng& rng, const PlaneAugmentOptions& options);

// A window of a sequence, owned, in repr::encode's layout (rotations as matrices).
struct WindowMotion {
  int64_t frames = 0;
  std::vector<float> local_rot;     // [F, 52, 3, 3]
  std::vector<float> trans;         // [F, 3] pelvis
  std::vector<float> joints;        // [F, 52, 3]
  std::vector<float> object_rot;    // [F, 3, 3] column convention
  std::vector<float> object_trans;  // [F, 3]
  std::vector<float> contacts;      // [F, 60] (unchanged by the transform)
  std::vector<float> local_points;  // [F, 60, 3] object rest frame (unchanged)

  repr::Motion<const float> view() const;
};

// Frames [first, first + count) of s moved by tf: the root orientation Q R0, pelvis, joints and object
// translation Q p + shift, object rotation Q R. Computed in double, stored as float.
WindowMotion cut_window(const Sequence& s, int64_t first, int64_t count, const PlaneTransform& tf);

struct CloudAugmentOptions {
  double rotate_prob = 0.3;  // pcd_augment_rot_z: angle ~ U(-2 pi, 2 pi) about z
  double jitter_prob = 0.3;  // pcd_augment_jitter: every coordinate + U(-jitter, jitter)
  double jitter = 0.01;      // m
};

// What augment_cloud did.
struct CloudAugment {
  bool rotated = false, jittered = false;
  double angle = 0;
};

// points, normals [N, 3]. Rotation first (points and normals), then the jitter (points only: it moves
// points within 1 cm along a surface whose normals it does not change). Always draws the same number
// of values.
CloudAugment augment_cloud(std::vector<float>& points, std::vector<float>& normals, nn::Rng& rng,
                           const CloudAugmentOptions& options);

}  // namespace hoidini::data
