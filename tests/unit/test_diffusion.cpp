// core/diffusion: the cosine schedule against its closed form and the spec's table, forward noising
// and the x0 loss, the DDIM chain against the eps-form update of spec 6.3 written out here, the
// rollout's segments, prefix, noise streams and per-segment root transforms (with a scripted model),
// the in-place root-transform token against a freshly encoded memory, and the canonical start state.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "body/builtin_body.h"
#include "body/skeleton.h"
#include "diffusion/sampler.h"
#include "diffusion/start_state.h"
#include "repr/features.h"
#include "support/cphoi_fixture.h"
#include "support/errors.h"
#include "support/meshes.h"
#include "support/assets.h"

namespace hoidini::test {
namespace {

using diffusion::Schedule;
using nn::CView;
using nn::View;

constexpr double kPi = std::numbers::pi;
constexpr int64_t kF = repr::kFeatureDim;

// abar(s) of the cosine schedule, written independently of schedule.cpp.
double f_cos(double s) {
  return std::pow(std::cos((s + 0.008) / 1.008 * kPi / 2), 2);
}
// abar_t for T = 8 in closed form: unclipped steps telescope to f((t+1)/T) / f(0); the last beta is
// clipped at 0.999; abar_{-1} = 1.
double ab8(int64_t t) {
  if (t < 0) return 1.0;
  return t < 7 ? f_cos((t + 1) / 8.0) / f_cos(0) : f_cos(7 / 8.0) / f_cos(0) * 0.001;
}

TEST(Schedule, CosineT8MatchesClosedFormAndSpecTable) {
  const Schedule s = Schedule::cosine(8);
  ASSERT_EQ(s.steps(), 8);
  for (int t = 0; t < 8; ++t) EXPECT_NEAR(s.alpha_bar()[t], ab8(t), 1e-12) << t;
  EXPECT_DOUBLE_EQ(s.betas()[7], 0.999);
  // Spec 6.1's printed values (5-6 significant digits).
  const double beta[8] = {0.04220, 0.11567, 0.19219, 0.27825, 0.38362, 0.52604, 0.74027, 0.99900};
  const double ab[8] = {0.957805, 0.847012, 0.684227, 0.493844, 0.304395, 0.144272, 0.037472, 3.7e-5};
  for (int t = 0; t < 8; ++t) {
    EXPECT_NEAR(s.betas()[t], beta[t], 1e-5) << t;
    EXPECT_NEAR(s.alpha_bar()[t], ab[t], 1e-6) << t;
    EXPECT_DOUBLE_EQ(s.sqrt_alpha_bar()[t], std::sqrt(s.alpha_bar()[t]));
    EXPECT_DOUBLE_EQ(s.sqrt_one_minus_alpha_bar()[t], std::sqrt(1 - s.alpha_bar()[t]));
  }
  EXPECT_EQ(s.alpha_bar_at(-1), 1.0);
  EXPECT_EQ(s.alpha_bar_at(3), s.alpha_bar()[3]);
  EXPECT_TRUE(contains(error_of([&] { s.alpha_bar_at(8); }), "outside [-1, 8)"));
  EXPECT_TRUE(contains(error_of([] { Schedule::cosine(0); }), "steps must be >= 1"));
}

TEST(Schedule, AlphaBarIsMonotoneInZeroOneForAnyT) {
  for (int64_t T : {1, 2, 8, 40, 1000}) {
    const Schedule s = Schedule::cosine(T);
    double prev = 1.0;
    for (int64_t t = 0; t < T; ++t) {
      EXPECT_GT(s.betas()[t], 0) << T << " " << t;
      EXPECT_LE(s.betas()[t], 0.999) << T << " " << t;
      EXPECT_LT(s.alpha_bar()[t], prev) << T << " " << t;
      EXPECT_GT(s.alpha_bar()[t], 0) << T << " " << t;
      prev = s.alpha_bar()[t];
    }
  }
}

TEST(Schedule, QSampleAndX0Loss) {
  const Schedule s = Schedule::cosine(8);
  const int64_t n = 2 * 3 * 5;
  std::vector<double> x0(n), eps(n), xt(n);
  nn::Rng rng(5);
  for (int64_t i = 0; i < n; ++i) x0[i] = rng.normal(), eps[i] = rng.normal();
  for (int64_t t : {0, 4, 7}) {
    s.q_sample<double>(View<double>(xt.data(), {2, 3, 5}), CView<double>(x0.data(), {2, 3, 5}), t,
                       CView<double>(eps.data(), {2, 3, 5}));
    const double ab = ab8(t);
    for (int64_t i = 0; i < n; ++i)
      EXPECT_NEAR(xt[i], std::sqrt(ab) * x0[i] + std::sqrt(1 - ab) * eps[i], 1e-12);
  }
  // In place (x_t aliases x0).
  std::vector<double> inplace = x0;
  s.q_sample<double>(View<double>(inplace.data(), {2, 3, 5}), CView<double>(inplace.data(), {2, 3, 5}), 7,
                     CView<double>(eps.data(), {2, 3, 5}));
  EXPECT_EQ(inplace, xt);
  EXPECT_TRUE(contains(error_of([&] {
                         s.q_sample<double>(View<double>(xt.data(), {2, 3, 5}),
                                            CView<double>(x0.data(), {2, 3, 5}), 8,
                                            CView<double>(eps.data(), {2, 3, 5}));
                       }),
                       "outside [0, 8)"));

  // Loss per sample = mean squared error over its [P, F]; backward against central differences.
  std::vector<double> loss(2);
  diffusion::x0_loss<double>(loss, CView<double>(xt.data(), {2, 3, 5}), CView<double>(x0.data(), {2, 3, 5}));
  for (int b = 0; b < 2; ++b) {
    double e = 0;
    for (int i = 0; i < 15; ++i) e += std::pow(xt[b * 15 + i] - x0[b * 15 + i], 2);
    EXPECT_NEAR(loss[b], e / 15, 1e-12);
  }
  const std::vector<double> d_loss = {0.7, -1.3};
  std::vector<double> grad(n), lp(2), lm(2);
  diffusion::x0_loss_backward<double>(View<double>(grad.data(), {2, 3, 5}),
                                      CView<double>(xt.data(), {2, 3, 5}),
                                      CView<double>(x0.data(), {2, 3, 5}), d_loss);
  for (int64_t i = 0; i < n; i += 7) {
    std::vector<double> p = xt, m = xt;
    p[i] += 1e-6, m[i] -= 1e-6;
    diffusion::x0_loss<double>(lp, CView<double>(p.data(), {2, 3, 5}), CView<double>(x0.data(), {2, 3, 5}));
    diffusion::x0_loss<double>(lm, CView<double>(m.data(), {2, 3, 5}), CView<double>(x0.data(), {2, 3, 5}));
    const double fd = (d_loss[0] * (lp[0] - lm[0]) + d_loss[1] * (lp[1] - lm[1])) / 2e-6;
    EXPECT_NEAR(grad[i], fd, 1e-7) << i;
  }
}

// A denoiser whose x0 depends on x_t and t, so every step of the chain shows in the result.
void toy_denoise(double* x0, const double* x_t, int64_t n, int64_t t) {
  for (int64_t i = 0; i < n; ++i) x0[i] = 0.6 * x_t[i] + 0.1 * static_cast<double>(t) - 0.02 * i;
}

TEST(Ddim, ChainFollowsTheEpsFormUpdate) {
  const Schedule s = Schedule::cosine(8);
  const int64_t n = 2 * 4 * 3;
  std::vector<double> z(n), out(n);
  nn::Rng rng(11);
  for (double& v : z) v = rng.normal();
  std::vector<int64_t> seen;
  diffusion::SampleHooks hooks;
  std::vector<int64_t> progress;
  hooks.progress = [&](int64_t segment, int64_t step, int64_t total) {
    EXPECT_EQ(segment, 3);
    EXPECT_EQ(total, 8);
    progress.push_back(step);
  };
  diffusion::ddim_sample<double>(
      View<double>(out.data(), {2, 4, 3}), CView<double>(z.data(), {2, 4, 3}), s,
      [&](View<double> x0, CView<double> x_t, int64_t t) {
        seen.push_back(t);
        toy_denoise(x0.data, x_t.data, n, t);
      },
      hooks, 3);
  EXPECT_EQ(seen, (std::vector<int64_t>{7, 6, 5, 4, 3, 2, 1, 0}));
  EXPECT_EQ(progress, (std::vector<int64_t>{1, 2, 3, 4, 5, 6, 7, 8}));

  // Spec 6.3, step by step: eps = (x_t - sqrt(ab_t) x0) / sqrt(1 - ab_t); x = sqrt(ab_prev) x0 + sqrt(1 -
  // ab_prev) eps.
  std::vector<double> x = z, x0(n);
  for (int64_t t = 7; t >= 0; --t) {
    const double ab = ab8(t), ab_prev = ab8(t - 1);
    toy_denoise(x0.data(), x.data(), n, t);
    for (int64_t i = 0; i < n; ++i) {
      const double eps = (x[i] - std::sqrt(ab) * x0[i]) / std::sqrt(1 - ab);
      x[i] = std::sqrt(ab_prev) * x0[i] + std::sqrt(1 - ab_prev) * eps;
    }
  }
  for (int64_t i = 0; i < n; ++i) EXPECT_NEAR(out[i], x0[i], 1e-9) << i;
}

TEST(Ddim, CancelStopsBeforeTheNextStep) {
  const Schedule s = Schedule::cosine(8);
  std::vector<float> z(6, 0.5f), out(6);
  int calls = 0;
  diffusion::SampleHooks hooks;
  hooks.cancelled = [&] { return calls == 3; };
  const auto denoise = [&](View<float> x0, CView<float> x_t, int64_t) {
    ++calls;
    std::copy(x_t.begin(), x_t.end(), x0.begin());
  };
  EXPECT_THROW(diffusion::ddim_sample<float>(View<float>(out.data(), {1, 2, 3}),
                                             CView<float>(z.data(), {1, 2, 3}), s, denoise, hooks),
               diffusion::Cancelled);
  EXPECT_EQ(calls, 3);
}

// ---- the rollout --------------------------------------------------------------------------------

// A scripted model: every x0 is the last prefix frame with a constant forward velocity (heading
// frame) and no yaw rate, its contact values replaced by x_t's (which leaves the body alone, so the
// noise streams show in the output); records what the rollout hands it.
struct ScriptedModel final : diffusion::SegmentModel<double> {
  int64_t B, C, P;
  double speed;
  std::vector<std::vector<double>> tfms, prefixes;  // per segment
  ScriptedModel(int64_t b, int64_t c, int64_t p, double v) : B(b), C(c), P(p), speed(v) {}
  int64_t batch() const override { return B; }
  int64_t context_len() const override { return C; }
  int64_t pred_len() const override { return P; }
  int64_t features() const override { return kF; }
  void set_root_transforms(CView<double> tfm) override { tfms.emplace_back(tfm.begin(), tfm.end()); }
  void denoise(View<double> x0, CView<double> x_t, CView<double> prefix, int64_t t) override {
    if (t == 7) prefixes.emplace_back(prefix.begin(), prefix.end());
    for (int64_t b = 0; b < B; ++b)
      for (int64_t f = 0; f < P; ++f) {
        double* row = x0.data + (b * P + f) * kF;
        const double* last = prefix.data + (b * C + C - 1) * kF;
        std::copy_n(last, kF, row);
        for (int64_t i = repr::kContacts.begin; i < repr::kContacts.end(); ++i)
          row[i] = x_t.data[(b * P + f) * kF + i];
        row[repr::kRootLinVel.begin] = 0;
        row[repr::kRootLinVel.begin + 1] = speed;
        row[repr::kRootRotVel.begin] = 0;
      }
  }
};

const body::BodyModel& builtin() {
  static const body::BodyModel& m = builtin_body();
  return m;
}
const repr::Normalizer& identity_normalizer() {
  static const repr::Normalizer n(std::vector<float>(kF, 0.f), std::vector<float>(kF, 1.f));
  return n;
}

struct Start {
  std::vector<double> prefix, tfm;  // [B, C, F], [B, 4, 4]
};
Start canonical_prefix(int64_t B, int64_t C, double yaw = 0) {
  diffusion::SceneSpec scene;
  scene.start.yaw = yaw;
  const diffusion::StartState s =
      diffusion::canonical_start(builtin(), cube_mesh(0.04f), scene, identity_normalizer(), C);
  Start out;
  for (int64_t b = 0; b < B; ++b) {
    out.prefix.insert(out.prefix.end(), s.features.begin(), s.features.end());
    out.tfm.insert(out.tfm.end(), s.decode_tfm.begin(), s.decode_tfm.end());
  }
  return out;
}

diffusion::Rollout<double> run(ScriptedModel& m, const Start& st, int64_t frames, uint64_t seed) {
  diffusion::RolloutOptions opt;
  opt.n_frames = frames;
  opt.seed = seed;
  return diffusion::rollout<double>(m, Schedule::cosine(8), identity_normalizer(),
                                    CView<double>(st.prefix.data(), {m.B, m.C, kF}),
                                    CView<double>(st.tfm.data(), {m.B, 4, 4}), opt);
}

TEST(Rollout, SegmentCount) {
  EXPECT_EQ(diffusion::rollout_segments(115, 15, 100), 1);
  EXPECT_EQ(diffusion::rollout_segments(16, 15, 100), 1);
  EXPECT_EQ(diffusion::rollout_segments(100, 15, 100), 1);
  EXPECT_EQ(diffusion::rollout_segments(116, 15, 100), 2);
  EXPECT_EQ(diffusion::rollout_segments(215, 15, 100), 2);
  EXPECT_EQ(diffusion::rollout_segments(216, 15, 100), 3);
  EXPECT_TRUE(contains(error_of([] { diffusion::rollout_segments(15, 15, 100); }), "leave none to generate"));
}

TEST(Rollout, PrefixKeptSegmentsChainAndRootTransformFollowsTheBody) {
  const int64_t B = 2, C = 3, P = 5, frames = 14;  // 3 segments, the last cut to 1 frame
  const double v = 0.05;                           // m/frame forward
  const Start st = canonical_prefix(B, C);
  ScriptedModel m(B, C, P, v);
  const diffusion::Rollout<double> r = run(m, st, frames, 9);
  ASSERT_EQ(r.segments, 3);
  ASSERT_EQ(r.frames, frames);
  ASSERT_EQ(r.features.size(), size_t(B * frames * kF));
  ASSERT_EQ(m.tfms.size(), 3u);
  ASSERT_EQ(m.prefixes.size(), 3u);
  for (int64_t b = 0; b < B; ++b)
    for (int64_t i = 0; i < C * kF; ++i)
      ASSERT_EQ(r.features[b * frames * kF + i], st.prefix[b * C * kF + i]) << "prefix kept bit for bit";
  // Segment k's prefix is the last C frames of the output so far.
  for (int64_t k = 1; k < 3; ++k)
    for (int64_t b = 0; b < B; ++b)
      for (int64_t i = 0; i < C * kF; ++i)
        ASSERT_EQ(m.prefixes[k][b * C * kF + i], r.features[(b * frames + k * P) * kF + i]) << k;

  // The root token of segment k is the world root of buffer frame k P (the first of its prefix): the
  // standing start's root, moved forward by the frames of velocity before it, along the heading.
  const body::Pose pose = diffusion::standing_pose(builtin(), {});
  const body::Mat3 r0 = pose.rotation(0);
  for (int64_t k = 0; k < 3; ++k) {
    const double moved = v * std::max<int64_t>(0, k * P - C);
    // Heading-frame velocity (0, v) in the decode transform's rotation: the start's heading.
    const double* dt = st.tfm.data();
    const double want[3] = {pose.root[0] + dt[1] * moved, pose.root[1] + dt[5] * moved, pose.root[2]};
    for (int64_t b = 0; b < B; ++b) {
      const double* tk = m.tfms[k].data() + b * 16;
      EXPECT_TRUE(std::equal(tk, tk + 16, r.root_tfms.begin() + (b * r.segments + k) * 16))
          << "recorded = returned";
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(tk[4 * i + 3], want[i], 1e-6) << "segment " << k << " axis " << i;
        for (int j = 0; j < 3; ++j) EXPECT_NEAR(tk[4 * i + j], r0[3 * i + j], 1e-6) << k;
      }
      EXPECT_EQ(tk[15], 1.0);
    }
  }
  // The body walks forward (+y, facing direction) between the tokens: the recomputation is not a copy.
  EXPECT_GT(m.tfms[2][7] - m.tfms[1][7], 0.9 * v * P);
}

TEST(Rollout, NoiseDependsOnSeedSegmentAndSampleOnly) {
  const int64_t C = 3, P = 4, frames = 11;
  ScriptedModel one(1, C, P, 0.0), three(3, C, P, 0.0), other(1, C, P, 0.0);
  const diffusion::Rollout<double> a = run(one, canonical_prefix(1, C), frames, 21);
  const diffusion::Rollout<double> b = run(three, canonical_prefix(3, C), frames, 21);
  const diffusion::Rollout<double> c = run(other, canonical_prefix(1, C), frames, 22);
  const size_t n = frames * kF;
  EXPECT_TRUE(std::equal(a.features.begin(), a.features.end(), b.features.begin()))
      << "sample 0 is the same in a batch of 1 and of 3";
  EXPECT_FALSE(std::equal(b.features.begin(), b.features.begin() + n, b.features.begin() + n))
      << "samples of a batch get their own noise";
  EXPECT_NE(a.features, c.features) << "another seed, other noise";
  // Segments draw their own streams; the same (seed, segment, sample) gives the same stream.
  std::vector<float> z0(2 * 10), z1(2 * 10), z0b(10);
  diffusion::segment_noise<float>(View<float>(z0.data(), {2, 10}), 5, 0);
  diffusion::segment_noise<float>(View<float>(z1.data(), {2, 10}), 5, 1);
  diffusion::segment_noise<float>(View<float>(z0b.data(), {1, 10}), 5, 0);
  EXPECT_TRUE(std::equal(z0b.begin(), z0b.end(), z0.begin()));
  EXPECT_FALSE(std::equal(z0.begin(), z0.begin() + 10, z1.begin()));
  double mean = 0, sq = 0;
  std::vector<float> big(1 << 16);
  diffusion::segment_noise<float>(View<float>(big.data(), {1, int64_t(big.size())}), 1, 0);
  for (float x : big) mean += x, sq += double(x) * x;
  mean /= big.size();
  EXPECT_NEAR(mean, 0, 0.02);
  EXPECT_NEAR(sq / big.size() - mean * mean, 1, 0.03);
}

TEST(Rollout, RejectsBadShapes) {
  ScriptedModel m(1, 3, 4, 0);
  const Start st = canonical_prefix(2, 3);
  diffusion::RolloutOptions opt;
  EXPECT_TRUE(contains(error_of([&] {
                         diffusion::rollout<double>(m, Schedule::cosine(8), identity_normalizer(),
                                                    CView<double>(st.prefix.data(), {2, 3, kF}),
                                                    CView<double>(st.tfm.data(), {2, 4, 4}), opt);
                       }),
                       "rollout prefix"));
}

// The in-place root-transform token equals encode_condition's with that transform.
TEST(Rollout, SetRootTransformsMatchesAFreshMemory) {
  CphoiFixture<float> fx(2, 3);
  const std::vector<float> tfm_a = fx.tfm;
  std::vector<float> tfm_b = fx.tfm;
  for (int64_t b = 0; b < 2; ++b) {
    const double c = std::cos(0.3 + b), s = std::sin(0.3 + b);
    const float rot[16] = {float(c), float(-s), 0, 0.2f * b, float(s), float(c), 0, -0.4f,
                           0,        0,         1, 0.9f,     0,        0,        0, 1};
    std::copy(rot, rot + 16, tfm_b.begin() + 16 * b);
  }
  nn::Arena arena, scratch;
  nn::CphoiMemory<float> updated, fresh;
  auto cond = fx.condition(arena, {}, false);
  fx.net->encode_condition(updated, cond, nn::MemoryRows::guided(2), {}, arena, false);
  diffusion::set_root_transforms<float>(*fx.net, updated, CView<float>(tfm_b.data(), {2, 4, 4}), scratch);
  fx.tfm = tfm_b;
  auto cond_b = fx.condition(arena, {}, false);
  fx.net->encode_condition(fresh, cond_b, nn::MemoryRows::guided(2), {}, arena, false);
  ASSERT_NE(tfm_a, tfm_b);
  for (int64_t i = 0; i < fresh.tokens.numel(); ++i)
    ASSERT_NEAR(updated.tokens.data[i], fresh.tokens.data[i], 1e-6) << i;
  for (size_t l = 0; l < fresh.kv.size(); ++l)
    for (int64_t i = 0; i < fresh.kv[l].numel(); ++i)
      ASSERT_NEAR(updated.kv[l].data[i], fresh.kv[l].data[i], 1e-5) << l << " " << i;
}

// ---- start state --------------------------------------------------------------------------------

TEST(StartState, CanonicalSceneDecodesToTheStandingBodyAndTheObjectOnTheTable) {
  const int64_t C = 15;
  const geometry::Mesh mug = cube_mesh(0.04f);
  const diffusion::SceneSpec scene;
  const diffusion::StartState s = diffusion::canonical_start(builtin(), mug, scene, identity_normalizer(), C);
  ASSERT_EQ(s.frames, C);
  ASSERT_EQ(s.features.size(), size_t(C * kF));

  std::vector<float> rot(C * body::kJoints * 9), trans(C * 3), orot(C * 9), otrans(C * 3), contacts(C * 60);
  const repr::Motion<float> m{{rot.data(), {C, body::kJoints, 3, 3}},
                              {trans.data(), {C, 3}},
                              {},
                              {orot.data(), {C, 3, 3}},
                              {otrans.data(), {C, 3}},
                              {contacts.data(), {C, 60}},
                              {}};
  nn::Arena scratch(size_t{1} << 20);
  repr::decode<float>(m, CView<float>(s.features.data(), {C, kF}), CView<float>(s.decode_tfm.data(), {4, 4}),
                      scratch);
  const body::Pose pose = diffusion::standing_pose(builtin(), {});
  for (int64_t f : {int64_t(0), C - 1}) {
    EXPECT_NEAR(trans[f * 3 + 0], 0, 1e-4) << "pelvis above the origin";
    EXPECT_NEAR(trans[f * 3 + 1], 0, 1e-4);
    EXPECT_NEAR(trans[f * 3 + 2], pose.root[2], 1e-4);
    for (int i = 0; i < body::kJoints * 9; ++i)
      EXPECT_NEAR(rot[f * body::kJoints * 9 + i], pose.local[i], 1e-4) << i;
    for (int a = 0; a < 60; ++a) EXPECT_EQ(contacts[f * 60 + a], 0.f);
  }
  // Facing +y: the right wrist is on the +x side.
  const body::WorldPose w = body::world_pose(builtin(), pose);
  EXPECT_GT(w.joint(body::arm_joints(body::Side::Right).wrist)[0],
            w.joint(body::arm_joints(body::Side::Left).wrist)[0]);
  // The object: resting on the table top (z = 0.75 + its half height), inside the footprint, ahead.
  EXPECT_NEAR(otrans[2], 0.75 + 0.04, 1e-5);
  EXPECT_TRUE(scene.table.inside_footprint({otrans[0], otrans[1], 0.75}));
  EXPECT_GT(otrans[1], 0.35);
  EXPECT_GT(otrans[0], 0) << "in front of the right hand";
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(orot[i], i % 4 == 0, 1e-5);
}

TEST(StartState, TurnedStartAndChecks) {
  const geometry::Mesh box = cube_mesh(0.05f);
  const geometry::Table table = geometry::Table::rectangle({0.65, 0, 0.8}, 0.6, 1.0, 0);
  // Turned to face +x (yaw -90 degrees): the object spot turns with the body.
  const diffusion::StartPose start{0, 0, -kPi / 2};
  const body::ObjectPose o = diffusion::default_object_pose(box, table, start);
  EXPECT_NEAR(o.translation[0], 0.44, 1e-6);
  EXPECT_NEAR(o.translation[1], -0.17, 1e-6);
  EXPECT_NEAR(o.translation[2], 0.85, 1e-6);
  EXPECT_TRUE(
      contains(error_of([&] { diffusion::object_on_table(box, table, 3.0, 0, 0); }), "off the table"));
  EXPECT_TRUE(contains(
      error_of([] { diffusion::canonical_start(builtin(), cube_mesh(0.05f), {}, identity_normalizer(), 2); }),
      "at least 3 frames"));

  std::vector<float> feats(2 * kF, 0.f), tfm = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  const diffusion::StartState ok =
      diffusion::start_from_features(CView<float>(feats.data(), {2, kF}), CView<float>(tfm.data(), {4, 4}));
  EXPECT_EQ(ok.frames, 2);
  std::vector<float> scaled = tfm;
  scaled[0] = 2;
  EXPECT_TRUE(contains(error_of([&] {
                         diffusion::start_from_features(CView<float>(feats.data(), {2, kF}),
                                                        CView<float>(scaled.data(), {4, 4}));
                       }),
                       "not orthonormal"));
  feats[kF + 4] = NAN;
  EXPECT_TRUE(contains(
      error_of([&] {
        diffusion::start_from_features(CView<float>(feats.data(), {2, kF}), CView<float>(tfm.data(), {4, 4}));
      }),
      "non-finite feature at frame 1, index 4"));
}

}  // namespace
}  // namespace hoidini::test
