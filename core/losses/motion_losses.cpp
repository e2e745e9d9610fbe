#include "losses/motion_losses.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "body/skeleton.h"
#include "nn/check.h"

namespace hoidini::losses {

using body::kJoints;

namespace {

template <class T>
BatchFrames check_joints(View<T> loss, View<T> d_joints, CView<T> joints, const char* what) {
  const BatchFrames bf = batch_frames(joints.shape, {kJoints, 3}, what);
  check_shape(loss.shape, {bf.batch}, what);
  if (!d_joints.empty()) check_shape(d_joints.shape, joints.shape, what);
  return bf;
}

template <class T>
T sign(T x) {
  return x > T(0) ? T(1) : (x < T(0) ? T(-1) : T(0));
}

constexpr int kFeet[2] = {body::kLeftFoot, body::kRightFoot};
constexpr int kAnkles[2] = {body::kLeftAnkle, body::kRightAnkle};

}  // namespace

template <class T>
void joint_jitter(View<T> loss, View<T> d_joints, CView<T> joints, double fps, T grad_scale) {
  const BatchFrames bf = check_joints(loss, d_joints, joints, "joint_jitter");
  const int64_t windows = bf.frames - 3, stride = kJoints * 3;
  const double f3 = fps * fps * fps;
  static constexpr double kStencil[4] = {-1, 3, -3, 1};  // weights of x_f .. x_{f+3}
  // The jerk of (window, joint), zeroed below the threshold; recomputed by the gradient pass rather
  // than stored, so the term needs no scratch.
  const auto jerk = [&](const T* x, int64_t w, int j, double* e) {
    double m2 = 0;
    for (int c = 0; c < 3; ++c) {
      double v = 0;
      for (int s = 0; s < 4; ++s) v += kStencil[s] * double(x[(w + s) * stride + 3 * j + c]);
      e[c] = v * f3;
      m2 += e[c] * e[c];
    }
    if (std::sqrt(m2) < kJitterThreshold) e[0] = e[1] = e[2] = 0, m2 = 0;
    return m2;
  };
  for (int64_t b = 0; b < bf.batch; ++b) {
    loss[b] = T(0);
    if (windows < 1) continue;
    const T* x = joints.data + b * bf.frames * stride;
    double sum = 0, e[3];
    for (int64_t w = 0; w < windows; ++w)
      for (int j = 0; j < kJoints; ++j) sum += jerk(x, w, j, e);
    const double count = double(windows) * kJoints, value = std::sqrt(sum / count);
    loss[b] = T(value);
    if (d_joints.empty() || value == 0) continue;
    // d sqrt(sum / count) / d jerk = jerk / (count value)
    const double g = double(grad_scale) * f3 / (count * value);
    T* d = d_joints.data + b * bf.frames * stride;
    for (int64_t w = 0; w < windows; ++w)
      for (int j = 0; j < kJoints; ++j) {
        if (jerk(x, w, j, e) == 0) continue;
        for (int s = 0; s < 4; ++s)
          for (int c = 0; c < 3; ++c) d[(w + s) * stride + 3 * j + c] += T(g * kStencil[s] * e[c]);
      }
  }
}

template <class T>
void foot_skate(View<T> loss, View<T> d_joints, CView<T> joints, T grad_scale) {
  const BatchFrames bf = check_joints(loss, d_joints, joints, "foot_skate");
  const int64_t frames = bf.frames;
  const auto at = [&](int64_t b, int64_t f, int foot) {
    return ((b * frames + f) * kJoints + kFeet[foot]) * 3;
  };
  for (int64_t b = 0; b < bf.batch; ++b) {
    double floor[2] = {INFINITY, INFINITY};
    for (int foot = 0; foot < 2; ++foot)
      for (int64_t f = 0; f < frames; ++f)
        floor[foot] = std::min(floor[foot], double(joints.data[at(b, f, foot) + 2]));
    const auto pair_planted = [&](int foot, int64_t f) {
      return double(joints.data[at(b, f, foot) + 2]) - floor[foot] < kFootContactHeight &&
             double(joints.data[at(b, f + 1, foot) + 2]) - floor[foot] < kFootContactHeight;
    };
    int64_t pairs = 0;
    double sum = 0;
    for (int foot = 0; foot < 2; ++foot)
      for (int64_t f = 0; f + 1 < frames; ++f) {
        if (!pair_planted(foot, f)) continue;
        ++pairs;
        for (int c = 0; c < 2; ++c)
          sum += std::abs(double(joints.data[at(b, f + 1, foot) + c] - joints.data[at(b, f, foot) + c]));
      }
    loss[b] = pairs ? T(sum / (2.0 * double(pairs))) : T(0);
    if (d_joints.empty() || pairs == 0) continue;
    const T g = T(double(grad_scale) / (2.0 * double(pairs)));
    for (int foot = 0; foot < 2; ++foot)
      for (int64_t f = 0; f + 1 < frames; ++f) {
        if (!pair_planted(foot, f)) continue;
        for (int c = 0; c < 2; ++c) {
          const T s = g * sign(joints.data[at(b, f + 1, foot) + c] - joints.data[at(b, f, foot) + c]);
          d_joints.data[at(b, f + 1, foot) + c] += s;
          d_joints.data[at(b, f, foot) + c] -= s;
        }
      }
  }
}

template <class T>
void foot_plant(View<T> loss, View<T> d_joints, CView<T> joints, T grad_scale) {
  const BatchFrames bf = check_joints(loss, d_joints, joints, "foot_plant");
  const int64_t frames = bf.frames;
  for (int64_t b = 0; b < bf.batch; ++b) {
    const auto at = [&](int64_t f, int ankle) { return ((b * frames + f) * kJoints + kAnkles[ankle]) * 3; };
    // Each planted stretch [begin, end) of each ankle with its mean xy.
    struct Stretch {
      int ankle;
      int64_t begin, end;
      double mean[2];
    };
    std::vector<Stretch> stretches;
    for (int ankle = 0; ankle < 2; ++ankle) {
      double floor = INFINITY;
      for (int64_t f = 0; f < frames; ++f) floor = std::min(floor, double(joints.data[at(f, ankle) + 2]));
      for (int64_t f = 0; f < frames;) {
        int64_t e = f;
        while (e < frames && double(joints.data[at(e, ankle) + 2]) - floor < kFootPlantHeight) ++e;
        if (e - f >= 2) stretches.push_back({ankle, f, e, {0, 0}});
        f = std::max(e, f + 1);
      }
    }
    double sum = 0;
    int64_t count = 0;
    for (Stretch& s : stretches) {
      for (int c = 0; c < 2; ++c) {
        for (int64_t f = s.begin; f < s.end; ++f) s.mean[c] += double(joints.data[at(f, s.ankle) + c]);
        s.mean[c] /= double(s.end - s.begin);
      }
      for (int64_t f = s.begin; f < s.end; ++f)
        for (int c = 0; c < 2; ++c) sum += std::pow(double(joints.data[at(f, s.ankle) + c]) - s.mean[c], 2);
      count += s.end - s.begin;
    }
    const double value = count ? std::sqrt(sum / double(count)) : 0.0;
    loss[b] = T(value);
    if (d_joints.empty() || value == 0) continue;
    // d value / d x_f = (x_f - mean) / (count value): the mean's own terms sum to zero over a stretch.
    const double g = double(grad_scale) / (double(count) * value);
    for (const Stretch& s : stretches)
      for (int64_t f = s.begin; f < s.end; ++f)
        for (int c = 0; c < 2; ++c)
          d_joints.data[at(f, s.ankle) + c] += T(g * (double(joints.data[at(f, s.ankle) + c]) - s.mean[c]));
  }
}

template <class T>
void feet_floor_contact(View<T> loss, View<T> d_joints, CView<T> joints, T grad_scale) {
  const BatchFrames bf = check_joints(loss, d_joints, joints, "feet_floor_contact");
  const int64_t frames = bf.frames;
  for (int64_t b = 0; b < bf.batch; ++b) {
    double sum = 0;
    for (int64_t f = 0; f < frames; ++f) {
      const int64_t base = (b * frames + f) * kJoints * 3;
      const int64_t il = base + 3 * kFeet[0] + 2, ir = base + 3 * kFeet[1] + 2;
      const int64_t low = joints.data[ir] < joints.data[il] ? ir : il;
      const double e = double(joints.data[low]) - kFeetFloorHeight;
      sum += e * e;
      if (!d_joints.empty()) d_joints.data[low] += T(double(grad_scale) * 2 * e / double(frames));
    }
    loss[b] = frames > 0 ? T(sum / double(frames)) : T(0);
  }
}

#define HOI_INSTANTIATE(T)                                              \
  template void joint_jitter<T>(View<T>, View<T>, CView<T>, double, T); \
  template void foot_skate<T>(View<T>, View<T>, CView<T>, T);           \
  template void foot_plant<T>(View<T>, View<T>, CView<T>, T);           \
  template void feet_floor_contact<T>(View<T>, View<T>, CView<T>, T);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::losses
