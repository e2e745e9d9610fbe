// Training windows: the sampler draws every window of a split equally often, the xy-plane
// augmentation moves the world motion rigidly (the heading-invariant body features do not change,
// the object keeps its pose relative to the body and its contact points relative to the hand), and the
// point-cloud augmentation rotates normals with the points and keeps them unit.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "body/mat3.h"
#include "body/rotations.h"
#include "data/windows.h"
#include "geometry/sampling.h"
#include "support/errors.h"
#include "support/meshes.h"
#include "support/train_fixture.h"

namespace hoidini::test {
namespace {

TEST(WindowSampler, EveryWindowEquallyLikely) {
  // Window counts 1, 10, 0 (too short), 100.
  const data::WindowSampler s({25, 34, 24, 124}, 25);
  EXPECT_EQ(s.total(), 111);
  EXPECT_EQ(s.windows(2), 0);
  std::vector<std::vector<int64_t>> starts(4);
  nn::Rng rng(3);
  const int n = 222000;
  for (int i = 0; i < n; ++i) {
    const auto p = s.sample(rng);
    ASSERT_GE(p.start, 0);
    ASSERT_LT(p.start, s.windows(p.sequence));
    starts[p.sequence].push_back(p.start);
  }
  EXPECT_TRUE(starts[2].empty());
  const double expected[4] = {1, 10, 0, 100};
  for (int q = 0; q < 4; ++q) {
    const double want = n * expected[q] / 111, got = static_cast<double>(starts[q].size());
    EXPECT_NEAR(got, want, 5 * std::sqrt(want) + 1) << "sequence " << q;
  }
  // Starts of the long sequence are uniform: each decile holds a tenth of them.
  std::vector<int> decile(10);
  for (int64_t st : starts[3]) ++decile[st / 10];
  for (int d : decile) EXPECT_NEAR(d, starts[3].size() / 10.0, 5 * std::sqrt(starts[3].size() / 10.0));
  EXPECT_TRUE(contains(error_of([] { data::WindowSampler({10, 20}, 25); }), "has the 25 frames"));
}

TEST(PlaneAugment, DrawsWithItsProbabilityAndRanges) {
  nn::Rng rng(5);
  int applied = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const data::PlaneTransform tf = data::draw_plane_transform(rng, {0.5, 2.0});
    if (tf.yaw == 0 && tf.shift_x == 0 && tf.shift_y == 0) continue;
    ++applied;
    ASSERT_GE(tf.yaw, 0);
    ASSERT_LT(tf.yaw, 2 * std::numbers::pi);
    ASSERT_LE(std::abs(tf.shift_x), 2.0);
    ASSERT_LE(std::abs(tf.shift_y), 2.0);
  }
  EXPECT_NEAR(applied, n / 2, 5 * std::sqrt(n / 4.0));
}

// Position and rotation of the object in the heading frame of the pelvis, from the features and the
// processor transforms (tfm_f = [Rz(heading_f) | (pelvis_xy_f, ground)]).
struct Relative {
  std::vector<double> pos, rot;  // [F, 3], [F, 9]
};
Relative object_in_heading_frame(const std::vector<float>& feats, const std::vector<float>& tfms, int64_t F) {
  Relative r;
  for (int64_t f = 0; f < F; ++f) {
    const float* x = feats.data() + f * repr::kFeatureDim;
    const float* m = tfms.data() + f * 16;
    const double rz[9] = {m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]};
    const double pelvis[3] = {m[3], m[7], m[11] + x[repr::kRootHeight.begin]};
    double d[3], local[3];
    for (int k = 0; k < 3; ++k) d[k] = x[repr::kObjectTrans.begin + k] - pelvis[k];
    body::mat3_tvec(local, rz, d);
    r.pos.insert(r.pos.end(), local, local + 3);
    // The 6D feature holds R^T of our column-convention rotation (features.h).
    double d6[6], rt[9], rot[9], rel[9];
    for (int k = 0; k < 6; ++k) d6[k] = x[repr::kObjectRot6d.begin + k];
    body::rotation_6d_to_matrix(rt, d6);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) rot[i * 3 + j] = rt[j * 3 + i];
    body::mat3_mul_atb(rel, rz, rot);
    r.rot.insert(r.rot.end(), rel, rel + 9);
  }
  return r;
}

TEST(PlaneAugment, RotatedWindowReencodesConsistently) {
  const data::Sequence s = sequence_from_motion(random_motion(60, 11), "m");
  const int64_t F = 40, D = repr::kFeatureDim;
  // A turn that is not about the object's axes, so Q R and the reference's Q^T R differ.
  const data::PlaneTransform tf{2.1, 1.3, -0.7};
  const data::WindowMotion a = data::cut_window(s, 10, F, {}), b = data::cut_window(s, 10, F, tf);
  std::vector<float> fa(F * D), fb(F * D), ta(F * 16), tb(F * 16);
  repr::encode<float>(nn::View<float>(fa.data(), {F, D}), nn::View<float>(ta.data(), {F, 4, 4}), a.view());
  repr::encode<float>(nn::View<float>(fb.data(), {F, D}), nn::View<float>(tb.data(), {F, 4, 4}), b.view());

  // The body part is heading-invariant: identical up to float rounding.
  double worst = 0;
  for (int64_t f = 0; f < F; ++f)
    for (int64_t i = repr::kHumanPart.begin; i < repr::kHumanPart.end(); ++i)
      worst = std::max(worst, std::abs(double(fa[f * D + i]) - fb[f * D + i]));
  EXPECT_LT(worst, 2e-4);
  // Contacts and contact points are in the object's own frame: unchanged.
  for (int64_t f = 0; f < F; ++f)
    for (int64_t i = repr::kContactPart.begin; i < repr::kContactPart.end(); ++i)
      ASSERT_EQ(fa[f * D + i], fb[f * D + i]);
  // The heading turned by the yaw.
  const double h0 = std::atan2(ta[4], ta[0]), h1 = std::atan2(tb[4], tb[0]);
  EXPECT_NEAR(std::remainder(h1 - h0 - tf.yaw, 2 * std::numbers::pi), 0, 1e-5);
  // The object's world pose moved with the body: the same pose in the pelvis' heading frame.
  const Relative ra = object_in_heading_frame(fa, ta, F), rb = object_in_heading_frame(fb, tb, F);
  for (size_t i = 0; i < ra.pos.size(); ++i) ASSERT_NEAR(ra.pos[i], rb.pos[i], 2e-5) << i;
  for (size_t i = 0; i < ra.rot.size(); ++i) ASSERT_NEAR(ra.rot[i], rb.rot[i], 2e-5) << i;
  // And in world coordinates it is Q t + shift.
  double q[9];
  body::rotation_z(q, tf.yaw);
  for (int64_t f = 0; f < F; ++f) {
    const float* t = s.object_trans.data() + (10 + f) * 3;
    const double v[3] = {t[0], t[1], t[2]};
    double w[3];
    body::mat3_vec(w, q, v);
    EXPECT_NEAR(b.object_trans[f * 3], w[0] + tf.shift_x, 1e-5);
    EXPECT_NEAR(b.object_trans[f * 3 + 1], w[1] + tf.shift_y, 1e-5);
    EXPECT_NEAR(b.object_trans[f * 3 + 2], w[2], 1e-5);
  }
}

// World positions of the contact points R p_a + t, minus the right wrist, for every frame and anchor.
std::vector<double> contact_points_from_wrist(const data::WindowMotion& w,
                                              const double* rot_override = nullptr) {
  std::vector<double> out;
  for (int64_t f = 0; f < w.frames; ++f) {
    double r[9];
    for (int k = 0; k < 9; ++k) r[k] = rot_override ? rot_override[f * 9 + k] : w.object_rot[f * 9 + k];
    const float* wrist = w.joints.data() + (f * body::kJoints + body::kRightWrist) * 3;
    for (int a = 0; a < body::kAnchors; ++a) {
      const float* p = w.local_points.data() + (f * body::kAnchors + a) * 3;
      const double pa[3] = {p[0], p[1], p[2]};
      double v[3];
      body::mat3_vec(v, r, pa);
      for (int k = 0; k < 3; ++k) out.push_back(v[k] + w.object_trans[f * 3 + k] - wrist[k]);
    }
  }
  return out;
}

TEST(PlaneAugment, ContactPointsStayInTheHandFrame) {
  // Rotating the whole scene moves hand and object together: every contact point's offset from the
  // wrist turns by Q (so in the wrist's own frame, which also turns by Q, it does not move).
  const data::Sequence s = sequence_from_motion(random_motion(30, 4), "m");
  const int64_t F = 20;
  const data::PlaneTransform tf{0.9, -1.1, 0.4};
  const data::WindowMotion a = data::cut_window(s, 5, F, {}), b = data::cut_window(s, 5, F, tf);
  const std::vector<double> da = contact_points_from_wrist(a), db = contact_points_from_wrist(b);
  double q[9];
  body::rotation_z(q, tf.yaw);
  for (size_t i = 0; i < da.size(); i += 3) {
    double turned[3];
    body::mat3_vec(turned, q, da.data() + i);
    for (int k = 0; k < 3; ++k) ASSERT_NEAR(db[i + k], turned[k], 2e-5) << "value " << i + k;
  }
  // The reference's composition Q^T R (spec 16.1) breaks this, so the check above can fail.
  std::vector<double> wrong(F * 9);
  double qt[9];
  body::rotation_z(qt, -tf.yaw);
  for (int64_t f = 0; f < F; ++f) {
    double r[9];
    for (int k = 0; k < 9; ++k) r[k] = a.object_rot[f * 9 + k];
    body::mat3_mul(wrong.data() + f * 9, qt, r);
  }
  const std::vector<double> dw = contact_points_from_wrist(b, wrong.data());
  double worst = 0;
  for (size_t i = 0; i < da.size(); i += 3) {
    double turned[3];
    body::mat3_vec(turned, q, da.data() + i);
    for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(dw[i + k] - turned[k]));
  }
  EXPECT_GT(worst, 1e-3);
}

TEST(CloudAugment, NormalsRotateWithThePointsAndStayUnit) {
  const geometry::Mesh sphere = icosphere(0.1f, 2);
  nn::Rng sampler(7);
  const geometry::SurfaceSamples c = geometry::sample_surface(sphere, 200, sampler);
  // Rotation only.
  std::vector<float> p = c.points, n = c.normals;
  nn::Rng rng(8);
  const data::CloudAugment a = data::augment_cloud(p, n, rng, {1.0, 0.0, 0.01});
  ASSERT_TRUE(a.rotated);
  ASSERT_FALSE(a.jittered);
  ASSERT_GT(std::abs(std::sin(a.angle)), 0.05);  // a real turn, so the check below can fail
  double r[9];
  body::rotation_z(r, a.angle);
  for (size_t i = 0; i < p.size(); i += 3) {
    const double p0[3] = {c.points[i], c.points[i + 1], c.points[i + 2]};
    const double n0[3] = {c.normals[i], c.normals[i + 1], c.normals[i + 2]};
    double pr[3], nr[3];
    body::mat3_vec(pr, r, p0);
    body::mat3_vec(nr, r, n0);
    for (int k = 0; k < 3; ++k) {
      ASSERT_NEAR(p[i + k], pr[k], 1e-6);
      ASSERT_NEAR(n[i + k], nr[k], 1e-6);
    }
    ASSERT_NEAR(std::hypot(n[i], n[i + 1], n[i + 2]), 1.0, 1e-6);
  }
  // Jitter only: points move by at most 1 cm per coordinate, normals do not move.
  p = c.points;
  n = c.normals;
  const data::CloudAugment j = data::augment_cloud(p, n, rng, {0.0, 1.0, 0.01});
  ASSERT_TRUE(j.jittered && !j.rotated);
  double largest = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    ASSERT_LE(std::abs(p[i] - c.points[i]), 0.01f + 1e-7f);
    largest = std::max(largest, double(std::abs(p[i] - c.points[i])));
  }
  EXPECT_GT(largest, 0.005);
  EXPECT_EQ(n, c.normals);
  // The default probabilities: 0.3 each.
  int rotated = 0, jittered = 0;
  for (int i = 0; i < 4000; ++i) {
    p = c.points;
    n = c.normals;
    const data::CloudAugment d = data::augment_cloud(p, n, rng, {});
    rotated += d.rotated;
    jittered += d.jittered;
  }
  EXPECT_NEAR(rotated, 1200, 150);
  EXPECT_NEAR(jittered, 1200, 150);
}

}  // namespace
}  // namespace hoidini::test
