#include "losses/object_losses.h"

#include <algorithm>
#include <cmath>

#include "body/rotations.h"
#include "body/skeleton.h"
#include "nn/check.h"

namespace hoidini::losses {

namespace {

BatchFrames check_pose(const nn::Shape& rot, const nn::Shape& trans, const char* what) {
  const BatchFrames bf = batch_frames(rot, {3, 3}, what);
  check_shape(trans, {bf.batch, bf.frames, 3}, what);
  return bf;
}

template <class T>
T sign(T x) {
  return x > T(0) ? T(1) : (x < T(0) ? T(-1) : T(0));
}

}  // namespace

template <class T>
std::vector<GoalPose> return_to_start_goals(CView<T> rot, CView<T> trans, int64_t total_frames,
                                            int64_t src_frame, int64_t head, int64_t tail) {
  const BatchFrames bf = check_pose(rot.shape, trans.shape, "return_to_start_goals");
  HOI_CHECK(src_frame >= 0 && src_frame < bf.frames, "return_to_start_goals: source frame ", src_frame,
            " is not among the ", bf.frames, " frames given");
  HOI_CHECK(head >= 0 && tail >= 0 && total_frames >= 0, "return_to_start_goals: negative frame count");
  std::vector<GoalPose> goals(2);
  for (int64_t f = 0; f < std::min(head, total_frames); ++f) goals[0].frames.push_back(f);
  for (int64_t f = std::max<int64_t>(0, total_frames - tail); f < total_frames; ++f)
    goals[1].frames.push_back(f);
  for (GoalPose& g : goals)
    for (int64_t b = 0; b < bf.batch; ++b) {
      const int64_t i = b * bf.frames + src_frame;
      for (int k = 0; k < 3; ++k) g.trans.push_back(double(trans.data[3 * i + k]));
      for (int k = 0; k < 9; ++k) g.rot.push_back(double(rot.data[9 * i + k]));
    }
  return goals;
}

template <class T>
void goal_loss(View<T> loss, View<T> d_rot, View<T> d_trans, CView<T> rot, CView<T> trans,
               const GoalPose& goal, int64_t start_frame, T grad_scale) {
  const BatchFrames bf = check_pose(rot.shape, trans.shape, "goal_loss");
  check_shape(loss.shape, {bf.batch}, "goal_loss loss");
  if (!d_rot.empty()) check_shape(d_rot.shape, rot.shape, "goal_loss d_rot");
  if (!d_trans.empty()) check_shape(d_trans.shape, trans.shape, "goal_loss d_trans");
  HOI_CHECK(goal.trans.size() == size_t(3 * bf.batch) &&
                (goal.location_only || goal.rot.size() == size_t(9 * bf.batch)),
            "goal_loss: the goal has targets for ", goal.trans.size() / 3, " samples, the batch has ",
            bf.batch);
  std::vector<int64_t> frames;
  for (int64_t f : goal.frames)
    if (f >= start_frame && f < bf.frames) frames.push_back(f);
  const double m = double(frames.size());
  for (int64_t b = 0; b < bf.batch; ++b) {
    const double* tt = goal.trans.data() + 3 * b;
    const double* rt = goal.location_only ? nullptr : goal.rot.data() + 9 * b;
    double sum_t = 0, sum_r = 0;
    for (int64_t f : frames) {
      const int64_t i = b * bf.frames + f;
      for (int k = 0; k < 3; ++k) {
        const double e = double(trans.data[3 * i + k]) - tt[k];
        sum_t += e * e;
        if (!d_trans.empty()) d_trans.data[3 * i + k] += T(double(grad_scale) * 2 * e / (3 * m));
      }
      if (!rt) continue;
      double tr = 0;  // tr(R_f^T R*) = sum of the entrywise products
      for (int k = 0; k < 9; ++k) tr += double(rot.data[9 * i + k]) * rt[k];
      const double c = (tr - 1) / 2, lo = -1 + kGeodesicEps, hi = 1 - kGeodesicEps;
      sum_r += std::acos(std::clamp(c, lo, hi));
      if (d_rot.empty() || !(c > lo && c < hi)) continue;  // the clamp passes no gradient
      const double g = double(grad_scale) * (-1 / std::sqrt(1 - c * c)) / (2 * m);
      for (int k = 0; k < 9; ++k) d_rot.data[9 * i + k] += T(g * rt[k]);
    }
    loss[b] = m > 0 ? T(sum_t / (3 * m) + sum_r / m) : T(0);
  }
}

template <class T>
void object_static(View<T> loss, View<T> d_rot, View<T> d_trans, CView<T> rot, CView<T> trans,
                   CView<T> contacts, T grad_scale) {
  const BatchFrames bf = check_pose(rot.shape, trans.shape, "object_static");
  check_shape(contacts.shape, {bf.batch, bf.frames, body::kAnchors}, "object_static contacts");
  check_shape(loss.shape, {bf.batch}, "object_static loss");
  if (!d_rot.empty()) check_shape(d_rot.shape, rot.shape, "object_static d_rot");
  if (!d_trans.empty()) check_shape(d_trans.shape, trans.shape, "object_static d_trans");
  const int64_t frames = bf.frames;
  for (int64_t b = 0; b < bf.batch; ++b) {
    const T* r = rot.data + 9 * b * frames;
    const T* t = trans.data + 3 * b * frames;
    const auto has_contact = [&](int64_t f) {
      const T* c = contacts.data + (b * frames + f) * body::kAnchors;
      return std::any_of(c, c + body::kAnchors, [](T x) { return x > T(kStaticContactThreshold); });
    };
    // Adds the axis-angle gradient daa of frame f to d_rot through matrix -> axis-angle.
    const auto rot_backward = [&](int64_t f, const T* daa) {
      T dm[9];
      body::matrix_to_axis_angle_backward(dm, daa, r + 9 * f);
      for (int k = 0; k < 9; ++k) d_rot.data[9 * (b * frames + f) + k] += dm[k];
    };
    double sum = 0;
    for (int64_t s = 0; s < frames;) {
      if (has_contact(s)) {
        ++s;
        continue;
      }
      int64_t e = s + 1;
      while (e < frames && !has_contact(e)) ++e;
      if (e - s >= 2) {
        const double n = double(e - s) * 3;
        const T g = T(double(grad_scale) / n);
        T aa_s[3], daa_s[3] = {T(0), T(0), T(0)};
        body::matrix_to_axis_angle(aa_s, r + 9 * s);
        for (int64_t f = s + 1; f < e; ++f) {
          T aa[3], daa[3];
          body::matrix_to_axis_angle(aa, r + 9 * f);
          for (int k = 0; k < 3; ++k) {
            const T da = aa[k] - aa_s[k], dt = t[3 * f + k] - t[3 * s + k];
            sum += (std::abs(double(da)) + std::abs(double(dt))) / n;
            daa[k] = g * sign(da);
            daa_s[k] -= daa[k];
            if (!d_trans.empty()) {
              d_trans.data[3 * (b * frames + f) + k] += g * sign(dt);
              d_trans.data[3 * (b * frames + s) + k] -= g * sign(dt);
            }
          }
          if (!d_rot.empty()) rot_backward(f, daa);
        }
        if (!d_rot.empty()) rot_backward(s, daa_s);
      }
      s = e;
    }
    loss[b] = T(sum);
  }
}

#define HOI_INSTANTIATE(T)                                                                                \
  template std::vector<GoalPose> return_to_start_goals<T>(CView<T>, CView<T>, int64_t, int64_t, int64_t,  \
                                                          int64_t);                                       \
  template void goal_loss<T>(View<T>, View<T>, View<T>, CView<T>, CView<T>, const GoalPose&, int64_t, T); \
  template void object_static<T>(View<T>, View<T>, View<T>, CView<T>, CView<T>, CView<T>, T);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::losses
