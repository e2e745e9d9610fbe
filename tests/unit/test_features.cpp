// The 721-value representation and the normaliser: layout, encode -> decode round trips (world,
// canonical, a window from a later frame, float), the values of spec 3.2 computed independently from
// the generated motion, the last-frame extrapolations, decode's own rules (discarded predicted yaw,
// vel_corr, skipped outputs, root transform), input checks, and the normaliser's eps rule, statistics
// and file round trip.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <vector>

#include "body/mat3.h"
#include "body/rotations.h"
#include "nn/rng.h"
#include "repr/features.h"
#include "repr/normalizer.h"
#include "support/errors.h"
#include "support/motion_fixture.h"

namespace hoidini::test {
namespace {

using namespace hoidini::repr;
using body::kAnchors;
using body::kJoints;
using nn::Shape;

constexpr double kRoundTripTol = 1e-5;
constexpr double kPi = std::numbers::pi;

double max_diff(const double* a, const double* b, int64_t n) {
  double m = 0;
  for (int64_t i = 0; i < n; ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}
double max_diff(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  return max_diff(a.data(), b.data(), static_cast<int64_t>(std::min(a.size(), b.size())));
}

// Owned buffers for a decoded motion.
template <class T>
struct MotionBuf {
  int64_t frames;
  std::vector<T> local_rot, trans, joints, object_rot, object_trans, contacts, local_points;
  explicit MotionBuf(int64_t f)
      : frames(f),
        local_rot(f * kJoints * 9),
        trans(f * 3),
        joints(f * kJoints * 3),
        object_rot(f * 9),
        object_trans(f * 3),
        contacts(f * kAnchors),
        local_points(f * kAnchors * 3) {}
  Motion<T> view() {
    return {{local_rot.data(), {frames, kJoints, 3, 3}}, {trans.data(), {frames, 3}},
            {joints.data(), {frames, kJoints, 3}},       {object_rot.data(), {frames, 3, 3}},
            {object_trans.data(), {frames, 3}},          {contacts.data(), {frames, kAnchors}},
            {local_points.data(), {frames, kAnchors, 3}}};
  }
};

struct Encoded {
  std::vector<double> features, tfms;
};
Encoded encode_motion(const MotionFixture& m) {
  Encoded e{std::vector<double>(m.frames * kFeatureDim), std::vector<double>(m.frames * 16)};
  encode<double>({e.features.data(), {m.frames, kFeatureDim}}, {e.tfms.data(), {m.frames, 4, 4}}, m.view());
  return e;
}

MotionBuf<double> decode_all(const double* features, int64_t frames, const double* tfm) {
  nn::Arena arena(1 << 16);
  MotionBuf<double> out(frames);
  decode<double>(out.view(), {features, {frames, kFeatureDim}},
                 tfm ? CView<double>(tfm, {4, 4}) : CView<double>(), arena);
  return out;
}

// The largest error of a decoded motion against the fixture's frames [first, first + frames).
double motion_error(const MotionBuf<double>& d, const MotionFixture& m, int64_t first) {
  auto sub = [&](const std::vector<double>& v, int64_t per_frame) {
    return std::vector<double>(v.begin() + first * per_frame, v.begin() + (first + d.frames) * per_frame);
  };
  double e = 0;
  e = std::max(e, max_diff(d.local_rot, sub(m.local_rot, kJoints * 9)));
  e = std::max(e, max_diff(d.trans, sub(m.trans, 3)));
  e = std::max(e, max_diff(d.joints, sub(m.joints, kJoints * 3)));
  e = std::max(e, max_diff(d.object_rot, sub(m.object_rot, 9)));
  e = std::max(e, max_diff(d.object_trans, sub(m.object_trans, 3)));
  e = std::max(e, max_diff(d.contacts, sub(m.contacts, kAnchors)));
  e = std::max(e, max_diff(d.local_points, sub(m.local_points, kAnchors * 3)));
  return e;
}

// Rz(psi)^T (x, y): into the heading frame.
void to_heading(double* out, double psi, const double* v) {
  const double c = std::cos(psi), s = std::sin(psi);
  out[0] = c * v[0] + s * v[1];
  out[1] = -s * v[0] + c * v[1];
}

TEST(Features, LayoutSizes) {
  EXPECT_EQ(kHumanPart.size, 469);
  EXPECT_EQ(kContactPart.size, 240);
  EXPECT_EQ(kObjectPart.size, 12);
  EXPECT_EQ(kFeatureDim, 721);
  EXPECT_EQ(kHumanPart.size + kContactPart.size + kObjectPart.size, kFeatureDim);
  EXPECT_EQ(kRootHeight.size + kRootLinVel.size + kRootRotVel.size + kPoses.size + kJointPositions.size,
            kHumanPart.size);
  EXPECT_EQ(kPoses.size, 312);
  EXPECT_EQ(kJointPositions.begin, 316);
  EXPECT_EQ(kJointPositions.size, 153);
  EXPECT_EQ(kLocalPoints.size + kContacts.size, kContactPart.size);
  EXPECT_EQ(kContacts.begin, 649);
  EXPECT_EQ(kObjectRot6d.begin, 709);
  EXPECT_EQ(kObjectTrans.begin, 715);
  EXPECT_EQ(kObjectVel.begin, 718);
  EXPECT_EQ(kObjectVel.end(), kFeatureDim);
}

TEST(Features, RoundTripToTheWorld) {
  const MotionFixture m = random_motion(60, 1);
  const Encoded e = encode_motion(m);
  const double err = motion_error(decode_all(e.features.data(), m.frames, e.tfms.data()), m, 0);
  std::printf("round trip with the processor transform: max error %.3g\n", err);
  EXPECT_LE(err, kRoundTripTol);
}

// Without a transform the body comes back in the canonical frame of frame 0 (heading 0, pelvis over
// the origin, ground at 0), while the object stays in the world.
TEST(Features, RoundTripCanonical) {
  const MotionFixture m = random_motion(40, 2);
  const Encoded e = encode_motion(m);
  const MotionBuf<double> d = decode_all(e.features.data(), m.frames, nullptr);
  double rg[9], tg[3];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) rg[i * 3 + j] = e.tfms[i * 4 + j];
    tg[i] = e.tfms[i * 4 + 3];
  }
  MotionFixture want = m;
  auto untransform = [&](double* p) {
    const double q[3] = {p[0] - tg[0], p[1] - tg[1], p[2] - tg[2]};
    body::mat3_tvec(p, rg, q);
  };
  for (int64_t f = 0; f < m.frames; ++f) {
    untransform(want.trans.data() + f * 3);
    for (int k = 0; k < kJoints; ++k) untransform(want.joints.data() + (f * kJoints + k) * 3);
    double* r0 = want.local_rot.data() + f * kJoints * 9;
    double r[9];
    body::mat3_mul_atb(r, rg, r0);
    std::copy_n(r, 9, r0);
  }
  const double err = motion_error(d, want, 0);
  std::printf("canonical round trip: max error %.3g\n", err);
  EXPECT_LE(err, kRoundTripTol);
  EXPECT_NEAR(d.trans[0], 0, 1e-12);
  EXPECT_NEAR(d.trans[1], 0, 1e-12);
}

// A window from a later frame, decoded with that frame's processor transform, lands in the world
// (the transform of spec 8, with the frame-0 quirk of spec 16.2 fixed).
TEST(Features, RoundTripOfALaterWindow) {
  const MotionFixture m = random_motion(50, 3);
  const Encoded e = encode_motion(m);
  const int64_t start = 17;
  const double err = motion_error(
      decode_all(e.features.data() + start * kFeatureDim, m.frames - start, e.tfms.data() + start * 16), m,
      start);
  EXPECT_LE(err, kRoundTripTol);
}

TEST(Features, RoundTripInFloat) {
  const MotionFixture m = random_motion(100, 4);
  auto to_float = [](const std::vector<double>& v) { return std::vector<float>(v.begin(), v.end()); };
  const std::vector<float> lr = to_float(m.local_rot), tr = to_float(m.trans), jt = to_float(m.joints),
                           orr = to_float(m.object_rot), ot = to_float(m.object_trans),
                           ct = to_float(m.contacts), lp = to_float(m.local_points);
  const int64_t nf = m.frames;
  const Motion<const float> in{
      {lr.data(), {nf, kJoints, 3, 3}}, {tr.data(), {nf, 3}}, {jt.data(), {nf, kJoints, 3}},
      {orr.data(), {nf, 3, 3}},         {ot.data(), {nf, 3}}, {ct.data(), {nf, kAnchors}},
      {lp.data(), {nf, kAnchors, 3}}};
  std::vector<float> x(nf * kFeatureDim), tfms(nf * 16);
  encode<float>({x.data(), {nf, kFeatureDim}}, {tfms.data(), {nf, 4, 4}}, in);
  MotionBuf<float> d(nf);
  nn::Arena arena(1 << 16);
  decode<float>(d.view(), {x.data(), {nf, kFeatureDim}}, {tfms.data(), {4, 4}}, arena);
  auto err = [](const std::vector<float>& a, const std::vector<float>& b) {
    double e = 0;
    for (size_t i = 0; i < a.size(); ++i) e = std::max(e, std::abs(double(a[i]) - double(b[i])));
    return e;
  };
  const double e =
      std::max({err(d.local_rot, lr), err(d.trans, tr), err(d.joints, jt), err(d.object_rot, orr),
                err(d.object_trans, ot), err(d.contacts, ct), err(d.local_points, lp)});
  std::printf("float round trip over %lld frames: max error %.3g\n", static_cast<long long>(nf), e);
  EXPECT_LE(e, 1e-4);
}

// Spec 3.2, computed from the generated heading, tilt, pelvis and object, not from encode's code path.
TEST(Features, SpecificValues) {
  const MotionFixture m = random_motion(30, 5);
  const Encoded e = encode_motion(m);
  double ground = std::numeric_limits<double>::infinity();
  for (int64_t i = 0; i < m.frames * kJoints; ++i) ground = std::min(ground, m.joints[i * 3 + 2]);
  bool wrapped = false;  // the generated heading must cross +-pi somewhere
  for (int64_t f = 0; f + 1 < m.frames; ++f) {
    SCOPED_TRACE(f);
    wrapped = wrapped || std::abs(m.heading[f + 1] - m.heading[f]) > kPi;
    const double* x = e.features.data() + f * kFeatureDim;
    const double* p = m.trans.data() + f * 3;
    const double psi = m.heading[f];
    EXPECT_NEAR(x[kRootHeight.begin], p[2] - ground, 1e-12);
    const double v[2] = {p[3] - p[0], p[4] - p[1]};
    double vl[2];
    to_heading(vl, psi, v);
    EXPECT_NEAR(x[kRootLinVel.begin], vl[0], 1e-12);
    EXPECT_NEAR(x[kRootLinVel.begin + 1], vl[1], 1e-12);
    EXPECT_NEAR(x[kRootRotVel.begin], std::remainder(m.heading[f + 1] - psi, 2 * kPi), 1e-12);
    EXPECT_LT(std::abs(x[kRootRotVel.begin]), 0.5);  // the heading wraps through pi; the velocity does not
    // Root 6D = the first two rows of Ry(beta) Rx(gamma).
    const double tilt[3] = {0, m.tilt[f * 2], m.tilt[f * 2 + 1]};
    double r[9];
    body::euler_to_matrix(r, tilt, body::EulerOrder::ZYX);
    EXPECT_LE(max_diff(x + kPoses.begin, r, 6), 1e-12);
    // Joint 1's local 6D, and joint 20's position relative to the pelvis in the heading frame.
    EXPECT_LE(max_diff(x + kPoses.begin + 6, m.local_rot.data() + (f * kJoints + 1) * 9, 6), 1e-12);
    const double* j20 = m.joints.data() + (f * kJoints + 20) * 3;
    const double d[2] = {j20[0] - p[0], j20[1] - p[1]};
    double dl[2];
    to_heading(dl, psi, d);
    const double* xj = x + kJointPositions.begin + 3 * 19;
    EXPECT_NEAR(xj[0], dl[0], 1e-12);
    EXPECT_NEAR(xj[1], dl[1], 1e-12);
    EXPECT_NEAR(xj[2], j20[2] - p[2], 1e-12);
    // Object: the 6D is of R^T (the reference's row-vector convention), world translation, velocity.
    const double* ro = m.object_rot.data() + f * 9;
    const double rt[6] = {ro[0], ro[3], ro[6], ro[1], ro[4], ro[7]};
    EXPECT_LE(max_diff(x + kObjectRot6d.begin, rt, 6), 0.0);
    const double* to = m.object_trans.data() + f * 3;
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(x[kObjectTrans.begin + i], to[i]);
      EXPECT_NEAR(x[kObjectVel.begin + i], to[3 + i] - to[i], 1e-15);
    }
    EXPECT_LE(max_diff(x + kContacts.begin, m.contacts.data() + f * kAnchors, kAnchors), 0.0);
    EXPECT_LE(max_diff(x + kLocalPoints.begin, m.local_points.data() + f * kAnchors * 3, kAnchors * 3), 0.0);
    // Processor transform [Rz(psi) | (pelvis xy, ground)].
    const double* t = e.tfms.data() + f * 16;
    const double want[16] = {std::cos(psi),
                             -std::sin(psi),
                             0,
                             p[0],
                             std::sin(psi),
                             std::cos(psi),
                             0,
                             p[1],
                             0,
                             0,
                             1,
                             ground,
                             0,
                             0,
                             0,
                             1};
    EXPECT_LE(max_diff(t, want, 16), 1e-12);
  }
  EXPECT_TRUE(wrapped);
}

TEST(Features, LastFrameExtrapolations) {
  const MotionFixture m = random_motion(20, 6);
  const Encoded e = encode_motion(m);
  const int64_t l = m.frames - 1;
  const double* x = e.features.data() + l * kFeatureDim;
  const double* p = m.trans.data();
  double v[2];
  for (int i = 0; i < 2; ++i) {
    const double v2 = p[(l - 1) * 3 + i] - p[(l - 2) * 3 + i], v1 = p[l * 3 + i] - p[(l - 1) * 3 + i];
    v[i] = v1 + (v1 - v2);
  }
  double vl[2];
  to_heading(vl, m.heading[l], v);
  EXPECT_NEAR(x[kRootLinVel.begin], vl[0], 1e-12);
  EXPECT_NEAR(x[kRootLinVel.begin + 1], vl[1], 1e-12);
  const double a1 = std::remainder(m.heading[l] - m.heading[l - 1], 2 * kPi),
               a2 = std::remainder(m.heading[l - 1] - m.heading[l - 2], 2 * kPi);
  EXPECT_NEAR(x[kRootRotVel.begin], 2 * a1 - a2, 1e-12);
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(x[kObjectVel.begin + i], x[kObjectVel.begin - kFeatureDim + i]) << "object velocity repeats";
}

TEST(Features, AxisAngleInputMatchesMatrices) {
  const MotionFixture m = random_motion(12, 7);
  const Encoded e = encode_motion(m);
  std::vector<double> aa(m.frames * kJoints * 3);
  body::matrix_to_axis_angle<double>({aa.data(), {m.frames, kJoints, 3}},
                                     {m.local_rot.data(), {m.frames, kJoints, 3, 3}});
  Motion<const double> in = m.view();
  in.local_rot = {aa.data(), {m.frames, kJoints, 3}};
  std::vector<double> x(e.features.size());
  encode<double>({x.data(), {m.frames, kFeatureDim}}, {}, in);
  EXPECT_LE(max_diff(x, e.features), 1e-12);
}

// Spec 3.3 step 4: the yaw of the predicted root 6D is replaced by the integrated heading.
TEST(Features, DecodeDiscardsThePredictedYaw) {
  const MotionFixture m = random_motion(10, 8);
  Encoded e = encode_motion(m);
  const MotionBuf<double> want = decode_all(e.features.data(), m.frames, e.tfms.data());
  for (int64_t f = 0; f < m.frames; ++f) {
    double* d6 = e.features.data() + f * kFeatureDim + kPoses.begin;
    double r[9], rz[9], yawed[9];
    body::rotation_6d_to_matrix(r, d6);
    body::rotation_z(rz, 0.4 + 0.1 * static_cast<double>(f));
    body::mat3_mul(yawed, rz, r);
    body::matrix_to_rotation_6d(d6, yawed);
  }
  const MotionBuf<double> got = decode_all(e.features.data(), m.frames, e.tfms.data());
  EXPECT_LE(max_diff(got.local_rot, want.local_rot), 1e-12);
}

// vel_corr with a velocity that disagrees with the absolute prediction.
TEST(Features, ObjectTranslationIntegrator) {
  std::vector<double> x(4 * kFeatureDim, 0.0);
  for (int64_t f = 0; f < 4; ++f) {
    double* xf = x.data() + f * kFeatureDim;
    xf[kPoses.begin] = xf[kPoses.begin + 4] = 1;  // identity 6D root
    xf[kObjectRot6d.begin] = xf[kObjectRot6d.begin + 4] = 1;
    for (int i = 0; i < 3; ++i) {
      xf[kObjectTrans.begin + i] = 0.1 * static_cast<double>(f * (i + 1));
      xf[kObjectVel.begin + i] = 0.5;
    }
  }
  const MotionBuf<double> d = decode_all(x.data(), 4, nullptr);
  for (int i = 0; i < 3; ++i) {
    double p = x[kObjectTrans.begin + i];
    EXPECT_EQ(d.object_trans[i], p);
    for (int64_t f = 1; f < 4; ++f) {
      p = 0.9 * (p + 0.5) + 0.1 * x[f * kFeatureDim + kObjectTrans.begin + i];
      EXPECT_NEAR(d.object_trans[f * 3 + i], p, 1e-15);
    }
  }
}

TEST(Features, DecodeComputesOnlyRequestedOutputs) {
  const MotionFixture m = random_motion(15, 9);
  const Encoded e = encode_motion(m);
  const MotionBuf<double> all = decode_all(e.features.data(), m.frames, e.tfms.data());
  std::vector<double> joints(all.joints.size(), -7.0), obj(all.object_trans.size(), -7.0);
  Motion<double> some;
  some.joints = {joints.data(), {m.frames, kJoints, 3}};
  some.object_trans = {obj.data(), {m.frames, 3}};
  nn::Arena arena(1 << 16);
  decode<double>(some, {e.features.data(), {m.frames, kFeatureDim}}, {e.tfms.data(), {4, 4}}, arena);
  EXPECT_EQ(joints, all.joints);
  EXPECT_EQ(obj, all.object_trans);
}

TEST(Features, RootTransformIsTheDecodedRoot) {
  const MotionFixture m = random_motion(25, 10);
  const Encoded e = encode_motion(m);
  const MotionBuf<double> d = decode_all(e.features.data(), m.frames, e.tfms.data());
  for (int64_t f : {0, 1, 12, 24}) {
    double t[16];
    root_transform<double>({t, {4, 4}}, {e.features.data(), {m.frames, kFeatureDim}}, {e.tfms.data(), {4, 4}},
                           f);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(t[i * 4 + j], d.local_rot[f * kJoints * 9 + i * 3 + j], 1e-12);
      EXPECT_NEAR(t[i * 4 + 3], d.trans[f * 3 + i], 1e-12);
      EXPECT_EQ(t[12 + i], 0.0);
    }
    EXPECT_EQ(t[15], 1.0);
  }
}

TEST(Features, InputChecks) {
  MotionFixture m = random_motion(3, 11);
  std::vector<double> x(3 * kFeatureDim);
  EXPECT_EQ(error_of([&] { encode<double>({x.data(), {3, kFeatureDim}}, {}, m.view()); }), "");
  EXPECT_TRUE(contains(error_of([&] {
                         Motion<const double> in = m.view();
                         in.trans = {m.trans.data(), {2, 3}};
                         in.joints = {m.joints.data(), {2, kJoints, 3}};
                         in.local_rot = {m.local_rot.data(), {2, kJoints, 3, 3}};
                         encode<double>({x.data(), {2, kFeatureDim}}, {}, in);
                       }),
                       "at least 3 frames"));
  m.trans[4] += 0.01;  // SMPL-X's transl instead of the pelvis position
  EXPECT_TRUE(contains(error_of([&] {
                         encode<double>({x.data(), {3, kFeatureDim}}, {}, m.view());
                       }),
                       "trans must be the pelvis"));
  EXPECT_TRUE(contains(error_of([&] {
                         Motion<const double> in = m.view();
                         in.contacts = {};
                         encode<double>({x.data(), {3, kFeatureDim}}, {}, in);
                       }),
                       "contacts"));
  nn::Arena arena(1 << 16);
  MotionBuf<double> out(3);
  double tfm[12] = {};
  EXPECT_TRUE(contains(error_of([&] {
                         decode<double>(out.view(), {x.data(), {3, kFeatureDim}}, {tfm, {3, 4}}, arena);
                       }),
                       "transform"));
  EXPECT_TRUE(contains(error_of([&] {
                         decode<double>(out.view(), {x.data(), {3, 720}}, {}, arena);
                       }),
                       "expected [F, 721]"));
  MotionBuf<double> short_out(2);
  EXPECT_TRUE(contains(error_of([&] {
                         decode<double>(short_out.view(), {x.data(), {3, kFeatureDim}}, {}, arena);
                       }),
                       "local_rot"));
}

// ---- normaliser ----

std::vector<double> random_frames(int64_t n, uint64_t seed) {
  nn::Rng rng(seed);
  std::vector<double> x(n * kFeatureDim);
  for (int64_t r = 0; r < n; ++r)
    for (int64_t k = 0; k < kFeatureDim; ++k)
      x[r * kFeatureDim + k] =
          3.0 * std::sin(static_cast<double>(k)) + (0.1 + 0.01 * (k % 50)) * rng.normal();
  return x;
}

TEST(Normalizer, MeanUnbiasedStdAndEps) {
  const int64_t n = 50;
  std::vector<double> x = random_frames(n, 1);
  nn::Rng rng(2);
  for (int64_t r = 0; r < n; ++r) {
    double* xr = x.data() + r * kFeatureDim;
    xr[5] = 0.25;                               // constant: std 0 -> 1
    xr[6] = 2.0 + 5e-6 * (r % 2 ? 1.0 : -1.0);  // std ~5e-6 < eps -> 1
    xr[7] = 2.0 + 2e-5 * (r % 2 ? 1.0 : -1.0);  // std ~2e-5 >= eps: kept
  }
  const Normalizer nz = Normalizer::fit<double>({x.data(), {n, kFeatureDim}});
  EXPECT_FLOAT_EQ(nz.mean()[5], 0.25f);
  EXPECT_EQ(nz.stddev()[5], 1.0f);
  EXPECT_EQ(nz.stddev()[6], 1.0f);
  EXPECT_NEAR(nz.stddev()[7], 2e-5 * std::sqrt(double(n) / (n - 1)), 1e-9);
  // Frozen: the constant features keep std = eps (so a model's error there is scaled away), the rest
  // are as above.
  NormalizerStats stats;
  stats.add<double>({x.data(), {n, kFeatureDim}});
  const Normalizer frozen = stats.finish(NormalizerStats::Constant::Frozen);
  EXPECT_EQ(frozen.stddev()[5], float(kNormalizerEps));
  EXPECT_EQ(frozen.stddev()[6], float(kNormalizerEps));
  EXPECT_EQ(frozen.stddev()[7], nz.stddev()[7]);
  EXPECT_EQ(frozen.mean()[6], nz.mean()[6]);
  for (int k : {0, 100, 720}) {
    double mean = 0, ss = 0;
    for (int64_t r = 0; r < n; ++r) mean += x[r * kFeatureDim + k];
    mean /= n;
    for (int64_t r = 0; r < n; ++r) ss += (x[r * kFeatureDim + k] - mean) * (x[r * kFeatureDim + k] - mean);
    EXPECT_FLOAT_EQ(nz.mean()[k], static_cast<float>(mean));
    EXPECT_FLOAT_EQ(nz.stddev()[k], static_cast<float>(std::sqrt(ss / (n - 1))));
  }
}

TEST(Normalizer, BatchedStatisticsMatchOneShot) {
  const std::vector<double> x = random_frames(97, 3);
  const Normalizer one = Normalizer::fit<double>({x.data(), {97, kFeatureDim}});
  NormalizerStats s;
  int64_t r = 0;
  for (int64_t size : {1, 30, 0, 50, 16}) {
    s.add<double>({x.data() + r * kFeatureDim, {size, kFeatureDim}});
    r += size;
  }
  ASSERT_EQ(s.count(), 97);
  const Normalizer batched = s.finish();
  for (int64_t k = 0; k < kFeatureDim; ++k) {
    EXPECT_FLOAT_EQ(batched.mean()[k], one.mean()[k]);
    EXPECT_FLOAT_EQ(batched.stddev()[k], one.stddev()[k]);
  }
  EXPECT_TRUE(contains(error_of([] { NormalizerStats().finish(); }), "at least 2 frames"));
}

TEST(Normalizer, NormaliseDenormaliseAndBackward) {
  const std::vector<double> x = random_frames(20, 4);
  const Normalizer nz = Normalizer::fit<double>({x.data(), {20, kFeatureDim}});
  std::vector<double> y(x.size()), back(x.size());
  nz.normalize<double>({y.data(), {20, kFeatureDim}}, {x.data(), {20, kFeatureDim}});
  EXPECT_NEAR(y[3], (x[3] - nz.mean()[3]) / nz.stddev()[3], 1e-12);
  nz.denormalize<double>({back.data(), {20, kFeatureDim}}, {y.data(), {20, kFeatureDim}});
  EXPECT_LE(max_diff(back, x), 1e-12);
  std::vector<double> dy(x.size(), 1.0), dx(x.size());
  nz.denormalize_backward<double>({dx.data(), {20, kFeatureDim}}, {dy.data(), {20, kFeatureDim}});
  for (int64_t k : {0, 400, 720}) EXPECT_EQ(dx[kFeatureDim + k], static_cast<double>(nz.stddev()[k]));
  EXPECT_TRUE(contains(error_of([&] {
                         nz.normalize<double>({y.data(), {1, 700}}, {x.data(), {1, 700}});
                       }),
                       "721-value frames"));
}

TEST(Normalizer, FileRoundTripAndValidation) {
  const std::vector<double> x = random_frames(10, 5);
  const Normalizer nz = Normalizer::fit<double>({x.data(), {10, kFeatureDim}});
  nn::SafeTensorsWriter w;
  nz.write_to(w);
  const Normalizer back =
      Normalizer::read(nn::SafeTensorsFile::parse(w.serialize(), "normaliser.safetensors"));
  EXPECT_EQ(back.mean(), nz.mean());
  EXPECT_EQ(back.stddev(), nz.stddev());

  auto read_with = [](std::vector<float> mean, std::vector<float> sd) {
    nn::SafeTensorsWriter bad;
    bad.add<float>(kNormalizerMean, CView<float>(mean.data(), {static_cast<int64_t>(mean.size())}));
    if (!sd.empty())
      bad.add<float>(kNormalizerStd, CView<float>(sd.data(), {static_cast<int64_t>(sd.size())}));
    return error_of(
        [&] { Normalizer::read(nn::SafeTensorsFile::parse(bad.serialize(), "bad.safetensors")); });
  };
  const std::vector<float> ok(kFeatureDim, 1.0f);
  std::vector<float> nan_mean = ok, zero_std = ok;
  nan_mean[3] = std::numeric_limits<float>::quiet_NaN();
  zero_std[700] = 0.0f;
  EXPECT_EQ(read_with(ok, ok), "");
  EXPECT_TRUE(contains(read_with(std::vector<float>(720, 0.0f), ok), "normalizer.mean"));
  EXPECT_TRUE(contains(read_with(nan_mean, ok), "mean[3]"));
  EXPECT_TRUE(contains(read_with(ok, zero_std), "std[700]"));
  EXPECT_TRUE(contains(read_with(ok, {}), "normalizer.std"));
  EXPECT_TRUE(
      contains(error_of([] { Normalizer(std::vector<float>(kFeatureDim, 0.0f), {}); }), "expected 721"));
}

}  // namespace
}  // namespace hoidini::test
