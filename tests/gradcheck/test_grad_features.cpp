// Finite-difference checks in double of decode_backward: every decoded output under a random
// cotangent, with and without the processor transform, each output alone (the absent ones skipped),
// all at every element, so the cumulative heading and trajectory, the vel_corr recursion, 6D ->
// matrix, Euler ZYX and the yaw re-composition are all differentiated. The features are encoded from
// a plausible motion and then perturbed, so the 6D vectors are not orthonormal and velocities
// disagree with positions. The gradient buffer starts as NaN: an entry the backward leaves unwritten
// fails.
#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "body/rotations.h"
#include "nn/rng.h"
#include "repr/features.h"
#include "support/gradcheck.h"
#include "support/motion_fixture.h"

namespace hoidini::test {
namespace {

using namespace hoidini::repr;
using body::kAnchors;
using body::kJoints;

struct Buf {
  std::vector<double> data;
  nn::Shape shape;
  explicit Buf(nn::Shape s, double fill = 0.0) : data(static_cast<size_t>(s.numel()), fill), shape(s) {}
  View<double> view() { return {data.data(), shape}; }
  CView<double> cview() const { return {data.data(), shape}; }
};

// Every output of decode for F frames, as buffers.
struct Outputs {
  Buf local_rot, trans, joints, object_rot, object_trans, contacts, local_points;
  explicit Outputs(int64_t f)
      : local_rot({f, kJoints, 3, 3}),
        trans({f, 3}),
        joints({f, kJoints, 3}),
        object_rot({f, 3, 3}),
        object_trans({f, 3}),
        contacts({f, kAnchors}),
        local_points({f, kAnchors, 3}) {}
  std::vector<Buf*> all() {
    return {&local_rot, &trans, &joints, &object_rot, &object_trans, &contacts, &local_points};
  }
};

Buf perturbed_features(int64_t frames, uint64_t seed) {
  const MotionFixture m = random_motion(frames, seed);
  Buf x({frames, kFeatureDim});
  encode<double>(x.view(), {}, m.view());
  nn::Rng rng(seed + 50);
  for (double& v : x.data) v += 0.05 * rng.normal();
  return x;
}

Buf random_tfm(nn::Rng& rng) {
  Buf t({4, 4});
  const double aa[3] = {0.3 * rng.normal(), 0.3 * rng.normal(), rng.uniform(-3, 3)};
  double r[9];
  body::axis_angle_to_matrix(r, aa);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) t.data[i * 4 + j] = r[i * 3 + j];
    t.data[i * 4 + 3] = rng.normal();
  }
  t.data[15] = 1;
  return t;
}

// present: which of Outputs::all() carry a loss.
std::string check_decode(int64_t frames, uint64_t seed, bool with_tfm, const std::vector<bool>& present) {
  nn::Rng rng(seed);
  Buf x = perturbed_features(frames, seed);
  const Buf tfm = with_tfm ? random_tfm(rng) : Buf({0});
  const CView<double> tv = with_tfm ? tfm.cview() : CView<double>();
  Outputs out(frames), cot(frames);
  for (Buf* c : cot.all()) fill_normal(c->view(), rng);
  auto motion = [&](Outputs& o, bool cotangent) {
    const auto bufs = o.all();
    std::vector<View<double>> v(bufs.size());
    for (size_t k = 0; k < bufs.size(); ++k)
      if (!cotangent || present[k]) v[k] = bufs[k]->view();
    return Motion<double>{v[0], v[1], v[2], v[3], v[4], v[5], v[6]};
  };
  const Motion<double> mo = motion(out, false), mc = motion(cot, true);
  nn::Arena arena(1 << 20);
  Buf grad({frames, kFeatureDim}, std::numeric_limits<double>::quiet_NaN());
  decode_backward<double>(
      grad.view(),
      {mc.local_rot, mc.trans, mc.joints, mc.object_rot, mc.object_trans, mc.contacts, mc.local_points},
      x.cview(), tv, arena);
  auto loss = [&] {
    decode<double>(mo, x.cview(), tv, arena);
    double l = 0;
    const auto o = out.all(), c = cot.all();
    for (size_t k = 0; k < o.size(); ++k)
      if (present[k]) l += dot(c[k]->cview(), o[k]->cview());
    return l;
  };
  GradCheckOptions opt;
  opt.full_check_limit = frames * kFeatureDim;
  opt.directions = 4;
  opt.seed = seed;
  return check_gradients(loss, {{"features", x.view(), grad.cview()}}, opt);
}

const std::vector<bool> kAll(7, true);

TEST(GradFeatures, AllOutputsWithTransform) {
  EXPECT_EQ(check_decode(8, 1, true, kAll), "");
}

TEST(GradFeatures, AllOutputsWithoutTransform) {
  EXPECT_EQ(check_decode(8, 2, false, kAll), "");
}

// One output at a time: each gradient path alone, and the skipped ones contribute nothing.
TEST(GradFeatures, EachOutputAlone) {
  for (int k = 0; k < 7; ++k) {
    SCOPED_TRACE(k);
    std::vector<bool> one(7, false);
    one[k] = true;
    EXPECT_EQ(check_decode(5, 10 + k, true, one), "");
  }
}

// A longer sequence: the integrators over many frames, still at every element.
TEST(GradFeatures, LongSequence) {
  EXPECT_EQ(check_decode(40, 3, true, kAll), "");
}

}  // namespace
}  // namespace hoidini::test
