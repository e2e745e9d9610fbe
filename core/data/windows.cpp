#include "data/windows.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "body/mat3.h"
#include "body/rotations.h"
#include "body/skeleton.h"

namespace hoidini::data {

namespace {

constexpr int kJ = body::kJoints, kA = body::kAnchors;

}  // namespace

WindowSampler::WindowSampler(const std::vector<int64_t>& frames, int64_t length) : length_(length) {
  HOI_CHECK(length >= 1, "window sampler: window length ", length, " must be positive");
  int64_t total = 0;
  for (int64_t f : frames) {
    total += std::max<int64_t>(0, f - length + 1);
    end_.push_back(total);
  }
  HOI_CHECK(total > 0, "window sampler: none of the ", frames.size(), " sequences has the ", length,
            " frames a window needs");
}

int64_t WindowSampler::windows(int64_t sequence) const {
  HOI_CHECK(sequence >= 0 && sequence < static_cast<int64_t>(end_.size()), "window sampler: no sequence ",
            sequence);
  return end_[sequence] - (sequence == 0 ? 0 : end_[sequence - 1]);
}

WindowSampler::Pick WindowSampler::sample(nn::Rng& rng) const {
  const int64_t w = rng.uniform_int(total());
  const auto it = std::upper_bound(end_.begin(), end_.end(), w);
  const int64_t seq = it - end_.begin();
  return {seq, w - (seq == 0 ? 0 : end_[seq - 1])};
}

PlaneTransform draw_plane_transform(nn::Rng& rng, const PlaneAugmentOptions& options) {
  const double u = rng.uniform();
  PlaneTransform tf{rng.uniform(0, 2 * std::numbers::pi), rng.uniform(-options.max_shift, options.max_shift),
                    rng.uniform(-options.max_shift, options.max_shift)};
  return u < options.prob ? tf : PlaneTransform{};
}

repr::Motion<const float> WindowMotion::view() const {
  const int64_t f = frames;
  return {{local_rot.data(), {f, kJ, 3, 3}}, {trans.data(), {f, 3}},        {joints.data(), {f, kJ, 3}},
          {object_rot.data(), {f, 3, 3}},    {object_trans.data(), {f, 3}}, {contacts.data(), {f, kA}},
          {local_points.data(), {f, kA, 3}}};
}

WindowMotion cut_window(const Sequence& s, int64_t first, int64_t count, const PlaneTransform& tf) {
  const repr::Motion<const float> m = s.motion(first, count);
  WindowMotion w;
  w.frames = count;
  const auto n = static_cast<size_t>(count);
  w.local_rot.resize(n * kJ * 9);
  w.trans.resize(n * 3);
  w.joints.resize(n * kJ * 3);
  w.object_rot.resize(n * 9);
  w.object_trans.resize(n * 3);
  w.contacts.assign(m.contacts.begin(), m.contacts.end());
  w.local_points.assign(m.local_points.begin(), m.local_points.end());

  double q[9];
  body::rotation_z(q, tf.yaw);
  const double shift[3] = {tf.shift_x, tf.shift_y, 0};
  auto move_point = [&](float* out, const float* p) {
    const double v[3] = {p[0], p[1], p[2]};
    double r[3];
    body::mat3_vec(r, q, v);
    for (int k = 0; k < 3; ++k) out[k] = static_cast<float>(r[k] + shift[k]);
  };
  auto move_rotation = [&](float* out, const double* r) {
    double qr[9];
    body::mat3_mul(qr, q, r);
    for (int k = 0; k < 9; ++k) out[k] = static_cast<float>(qr[k]);
  };
  for (int64_t f = 0; f < count; ++f) {
    for (int j = 0; j < kJ; ++j) {
      const float* aa = m.local_rot.data + (f * kJ + j) * 3;
      const double a[3] = {aa[0], aa[1], aa[2]};
      double r[9];
      body::axis_angle_to_matrix(r, a);
      float* out = w.local_rot.data() + (f * kJ + j) * 9;
      // Only the root is world-relative; the other joints' rotations are parent-relative.
      if (j == 0) {
        move_rotation(out, r);
      } else {
        for (int k = 0; k < 9; ++k) out[k] = static_cast<float>(r[k]);
      }
      move_point(w.joints.data() + (f * kJ + j) * 3, m.joints.data + (f * kJ + j) * 3);
    }
    move_point(w.trans.data() + f * 3, m.trans.data + f * 3);
    double r[9];
    for (int k = 0; k < 9; ++k) r[k] = m.object_rot.data[f * 9 + k];
    move_rotation(w.object_rot.data() + f * 9, r);
    move_point(w.object_trans.data() + f * 3, m.object_trans.data + f * 3);
  }
  return w;
}

CloudAugment augment_cloud(std::vector<float>& points, std::vector<float>& normals, nn::Rng& rng,
                           const CloudAugmentOptions& options) {
  HOI_CHECK(points.size() == normals.size() && points.size() % 3 == 0,
            "augment_cloud: points and normals must both be [N, 3]");
  CloudAugment a;
  a.rotated = rng.uniform() < options.rotate_prob;
  const double angle = rng.uniform(-2 * std::numbers::pi, 2 * std::numbers::pi);
  a.jittered = rng.uniform() < options.jitter_prob;
  if (a.rotated) {
    a.angle = angle;
    double r[9];
    body::rotation_z(r, angle);
    for (std::vector<float>* v : {&points, &normals})
      for (size_t i = 0; i < v->size(); i += 3) {
        const double p[3] = {(*v)[i], (*v)[i + 1], (*v)[i + 2]};
        double o[3];
        body::mat3_vec(o, r, p);
        for (int k = 0; k < 3; ++k) (*v)[i + k] = static_cast<float>(o[k]);
      }
  }
  for (float& p : points) {
    const double d = rng.uniform(-options.jitter, options.jitter);
    if (a.jittered) p = static_cast<float>(p + d);
  }
  return a;
}

}  // namespace hoidini::data
