#include "eval/action_features.h"

#include <array>
#include <cmath>

#include "body/skeleton.h"
#include "nn/check.h"

namespace hoidini::eval {

namespace {

using Vec3 = std::array<double, 3>;

// World -> the person's frame of the first frame.
struct Frame {
  double ox = 0, oy = 0, rx = 1, ry = 0;  // origin (floor point of the pelvis), right axis
  Vec3 point(const float* p) const {      // a position
    const double dx = p[0] - ox, dy = p[1] - oy;
    return {dx * rx + dy * ry, -dx * ry + dy * rx, p[2]};
  }
  Vec3 vector(double x, double y, double z) const { return {x * rx + y * ry, -x * ry + y * rx, z}; }
};

Frame person_frame(const float* joints0) {
  const float *l = joints0 + 3 * 1, *r = joints0 + 3 * 2;  // the hips
  const double x = r[0] - l[0], y = r[1] - l[1], n = std::hypot(x, y);
  HOI_CHECK(n > 1e-6, "action features: the hips coincide at the first frame");
  return {joints0[0], joints0[1], x / n, y / n};
}

}  // namespace

std::vector<float> action_features(const float* joints, const float* object_rot, const float* object_trans,
                                   int64_t frames, double fps) {
  HOI_CHECK(frames >= 2 && fps > 0, "action features: need at least 2 frames and fps > 0, got ", frames, ", ",
            fps);
  const int64_t J = body::kJoints, D = kActionFeatures;
  const Frame pf = person_frame(joints);
  std::vector<float> out(frames * D);
  const auto at = [&](int64_t f, int j) { return pf.point(joints + 3 * (f * J + j)); };
  for (int64_t f = 0; f < frames; ++f) {
    float* o = out.data() + f * D;
    for (int j = 0; j < J; ++j)
      for (const double v : at(f, j)) *o++ = float(v);
    const Vec3 obj = pf.point(object_trans + 3 * f);
    for (const double v : obj) *o++ = float(v);
    const float* R = object_rot + 9 * f;
    for (int row = 0; row < 2; ++row)  // rows of the person-frame rotation P R: P's rows on R's columns
      for (int c = 0; c < 3; ++c) *o++ = float(pf.vector(R[c], R[3 + c], R[6 + c])[row]);
    for (const int j : {body::kHead, body::kLeftWrist, body::kRightWrist}) {
      const Vec3 p = at(f, j);
      for (int k = 0; k < 3; ++k) *o++ = float(obj[k] - p[k]);
    }
    // Velocities by central differences (one-sided at the ends).
    const int64_t a = f == 0 ? 0 : f - 1, b = f + 1 == frames ? f : f + 1;
    const double scale = fps / double(b - a);
    const Vec3 oa = pf.point(object_trans + 3 * a), ob = pf.point(object_trans + 3 * b);
    for (int k = 0; k < 3; ++k) *o++ = float((ob[k] - oa[k]) * scale);
    for (const int j : {body::kLeftWrist, body::kRightWrist}) {
      const Vec3 pa = at(a, j), pb = at(b, j);
      for (int k = 0; k < 3; ++k) *o++ = float((pb[k] - pa[k]) * scale);
    }
  }
  return out;
}

}  // namespace hoidini::eval
