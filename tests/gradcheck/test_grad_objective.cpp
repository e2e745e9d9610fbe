// The segment objective of DNO (dno/objective.h), in double, against finite differences: the
// gradient of the weighted phase-1 and phase-2 terms with respect to the segment's features runs
// through de-normalisation, decoding of the whole buffer (earlier frames included), forward
// kinematics, skinning of the loss subset and every term. The scene is set up so that each term it
// can reach is active (asserted), so a term whose gradient is dropped or mis-wired fails the check.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "body/builtin_body.h"
#include "diffusion/start_state.h"
#include "dno/grasp_refine.h"
#include "dno/objective.h"
#include "dno/pipeline.h"
#include "geometry/vec.h"
#include "losses/contact.h"
#include "repr/features.h"
#include "repr/world_motion.h"
#include "support/gradcheck.h"
#include "support/meshes.h"
#include "support/assets.h"

namespace hoidini::test {
namespace {

using nn::CView;
using nn::View;
constexpr int64_t D = repr::kFeatureDim, C = 3, P = 4, A = body::kAnchors;

struct ObjectiveSetup {
  body::BodyModel body = builtin_body();
  geometry::Mesh box = box_mesh({0.04f, 0.03f, 0.05f});
  repr::Normalizer identity{std::vector<float>(D, 0.f), std::vector<float>(D, 1.f)};
  diffusion::StartState start;
  std::vector<double> history, x;
  std::vector<float> tfm;

  explicit ObjectiveSetup(const geometry::Table& table) {
    diffusion::SceneSpec scene;
    scene.table = table;
    start = diffusion::canonical_start(body, box, scene, identity, C);
    tfm.assign(start.decode_tfm.begin(), start.decode_tfm.end());
    history.assign((C + P) * D, 0.0);
    std::copy(start.features.begin(), start.features.end(), history.begin());
    // The segment: the last start frame with noise everywhere, the object pushed 1 cm into the table,
    // no contact in its first two frames and contact of the left hand's anchors in the last two.
    nn::Rng rng(3);
    x.resize(P * D);
    for (int64_t f = 0; f < P; ++f)
      for (int64_t i = 0; i < D; ++i) {
        double v = start.features[(C - 1) * D + i] + 0.02 * rng.normal();
        if (i == repr::kObjectTrans.begin + 2) v -= 0.01 * (f + 1);
        if (i >= repr::kContacts.begin && i < repr::kContacts.end())
          v = (f >= 2 && i - repr::kContacts.begin < A / 2 ? 0.9 : 0.1) + 0.01 * rng.normal();
        x[f * D + i] = v;
      }
  }
  diffusion::SegmentInput<double> input() const {
    return {0, C, {}, {}, CView<double>(history.data(), {1, C + P, D})};
  }
  CView<float> decode_tfm() const { return {tfm.data(), {1, 4, 4}}; }
};

// The loss and its gradient at x, with the terms of the last evaluation.
struct Evaluation {
  dno::SegmentObjective<double>& objective;
  const diffusion::SegmentInput<double> in;
  std::vector<double> losses, terms, grad;
  double operator()(const std::vector<double>& x) {
    grad.assign(x.size(), 0.0);
    objective(CView<double>(x.data(), {1, P, D}), in, losses, terms, View<double>(grad.data(), {1, P, D}));
    return losses[0];
  }
};

GradCheckOptions options() {
  GradCheckOptions o;
  o.step = 1e-6;
  o.atol = 1e-7;
  o.rtol = 1e-4;
  o.sampled_indices = 96;
  o.directions = 4;
  return o;
}

// The finite-difference check at x of the gradient of the last evaluation (at x).
std::string check_at(Evaluation& eval, std::vector<double> x) {
  const std::vector<double> grad = eval.grad;
  return check_gradients([&] { return eval(x); },
                         {{"x", View<double>(x.data(), {P, D}), CView<double>(grad.data(), {P, D})}}, options());
}

TEST(GradObjective, ObjectCentricTermsThroughDecoding) {
  ObjectiveSetup s(geometry::Table::canonical());
  const dno::LossScene scene(s.body, s.box, geometry::Table::canonical(), 1);
  // The default goals of a 7-frame job (the start pose over every frame) plus a requested pose.
  dno::GoalTarget goal{5, {0.2, 0.5, 0.9}, std::array<double, 9>{0, -1, 0, 1, 0, 0, 0, 0, 1}};
  const std::vector<losses::GoalPose> goals = dno::job_goals(
      CView<float>(s.start.features.data(), {1, C, D}), s.decode_tfm(), s.identity, C + P, {goal});
  dno::SegmentObjective<double> objective(scene, s.identity, s.decode_tfm(), dno::Objective::Object, {}, goals,
                                          nullptr);
  Evaluation eval{objective, s.input(), {}, {}, {}};
  eval(s.x);
  for (int t : {dno::kObjectTable, dno::kGoal, dno::kStatic}) EXPECT_GT(eval.terms[t], 0) << dno::term_name(t);
  for (int t = dno::kContact; t < dno::kTerms; ++t) EXPECT_EQ(eval.terms[t], 0) << dno::term_name(t);
  EXPECT_EQ(check_at(eval, s.x), "");
}

// A table over the standing body's hands (arms below its top) next to the object's.
geometry::Table low_table() {
  return geometry::Table::rectangle({0.0, 0.1, 0.95}, 1.2, 0.6, 0.0);
}

// The human-centric setup: legs as in the start (no noise on their rotations, the root's height or
// its tilt), so that the feet stay planted while the root's velocity slides them (foot skate), and
// the plan: the buffer itself with the left hand's anchors in contact.
dno::ContactPlan human_setup(ObjectiveSetup& s) {
  for (int64_t f = 0; f < P; ++f) {
    for (int64_t j : {0, 1, 2, 4, 5, 7, 8, 10, 11})
      for (int k = 0; k < 6; ++k) {
        const int64_t i = repr::kPoses.begin + 6 * j + k;
        s.x[f * D + i] = s.start.features[(C - 1) * D + i];
      }
    s.x[f * D + repr::kRootHeight.begin] = s.start.features[(C - 1) * D + repr::kRootHeight.begin];
  }
  std::vector<float> features(s.history.begin(), s.history.end());
  for (int64_t f = 0; f < P; ++f)
    for (int64_t i = 0; i < D; ++i) features[(C + f) * D + i] = float(s.x[f * D + i]);
  for (int64_t f = 0; f < C + P; ++f)
    for (int a = 0; a < A; ++a) features[f * D + repr::kContacts.begin + a] = a < A / 2 ? 0.9f : 0.1f;
  return dno::plan_from_features(CView<float>(features.data(), {1, C + P, D}), s.decode_tfm(), s.identity);
}

TEST(GradObjective, HumanCentricTermsThroughKinematicsAndSkinning) {
  ObjectiveSetup s(geometry::Table::canonical());
  const dno::LossScene scene(s.body, s.box, low_table(), 1);
  dno::ContactPlan plan = human_setup(s);
  const std::vector<losses::GoalPose> goals;
  dno::SegmentObjective<double> objective(scene, s.identity, s.decode_tfm(), dno::Objective::Human, {}, goals, &plan);
  Evaluation eval{objective, s.input(), {}, {}, {}};
  eval(s.x);
  for (int t : {dno::kContact, dno::kBodyTable, dno::kJitter, dno::kFootSkate})
    EXPECT_GT(eval.terms[t], 0) << dno::term_name(t);
  for (int t : {dno::kObjectTable, dno::kGoal, dno::kStatic}) EXPECT_EQ(eval.terms[t], 0) << dno::term_name(t);
  EXPECT_EQ(check_at(eval, s.x), "");
}

// The plan's object inside the right thigh (mid-way between hip and knee, the buffer's own pose):
// the object-in-body term reads the bones and its gradient goes through FK to the features.
TEST(GradObjective, AnObjectInTheThighPushesTheLegThroughKinematics) {
  ObjectiveSetup s(geometry::Table::canonical());
  const dno::LossScene scene(s.body, s.box, low_table(), 1);
  dno::ContactPlan plan = human_setup(s);
  std::vector<float> features(s.history.begin(), s.history.end());
  for (int64_t i = 0; i < P * D; ++i) features[C * D + i] = float(s.x[i]);
  const repr::WorldMotion w = repr::world_motion(CView<float>(features.data(), {C + P, D}),
                                                 CView<float>(s.tfm.data(), {4, 4}), s.identity, s.body);
  for (int64_t f = 0; f < C + P; ++f)
    for (int k = 0; k < 3; ++k)
      plan.object_trans[f * 3 + k] =
          0.5f * (w.joints[(f * body::kJoints + 2) * 3 + k] + w.joints[(f * body::kJoints + 5) * 3 + k]);
  const std::vector<losses::GoalPose> goals;
  dno::SegmentObjective<double> objective(scene, s.identity, s.decode_tfm(), dno::Objective::Human, {}, goals,
                                          &plan);
  Evaluation eval{objective, s.input(), {}, {}, {}};
  eval(s.x);
  EXPECT_GT(eval.terms[dno::kBodyObject], 0.005) << "the box's points are inside the thigh";
  EXPECT_EQ(check_at(eval, s.x), "");
}

// A drink's mouth goal (dno::MouthGoal, losses/mouth.h): the term reads the head bone against the
// plan's object, 0 without the goal. Its gradient is the term's with the root and the limbs held
// (losses::mouth_bend_backward): the other terms still check against finite differences, the mouth's
// reaches the features only through the spine's, neck's and head's rotations, and a small step
// against it lowers the term.
TEST(GradObjective, ADrinksMouthGoalBendsTheSpineThroughKinematics) {
  ObjectiveSetup s(geometry::Table::canonical());
  const dno::LossScene scene(s.body, s.box, low_table(), 1);
  ASSERT_TRUE(scene.mouth.has_value());
  dno::ContactPlan plan = human_setup(s);
  const std::vector<losses::GoalPose> goals;
  {
    dno::SegmentObjective<double> none(scene, s.identity, s.decode_tfm(), dno::Objective::Human, {}, goals,
                                       &plan);
    Evaluation eval{none, s.input(), {}, {}, {}};
    eval(s.x);
    EXPECT_EQ(eval.terms[dno::kMouth], 0);
  }
  plan.mouth = {C + 1, C + P - 1, {0.0, 0.0, 0.05}};
  dno::LossWeights others, only_mouth;
  others.mouth = 0;
  only_mouth.object_table = only_mouth.goal = only_mouth.keep_static = only_mouth.contact = 0;
  only_mouth.penetration = only_mouth.body_table = only_mouth.side_table = only_mouth.jitter = 0;
  only_mouth.foot_skate = only_mouth.release = only_mouth.foot_plant = only_mouth.body_object = 0;
  for (int t = 0; t < dno::kTerms; ++t)
    ASSERT_EQ(only_mouth.by_term()[size_t(t)], t == dno::kMouth ? 1 : 0) << t;
  dno::SegmentObjective<double> objective(scene, s.identity, s.decode_tfm(), dno::Objective::Human, others,
                                          goals, &plan);
  Evaluation eval{objective, s.input(), {}, {}, {}};
  eval(s.x);
  EXPECT_GT(eval.terms[dno::kMouth], 0.1) << "the plan's box is far below the head";
  EXPECT_EQ(std::string(dno::term_name(dno::kMouth)), "mouth");
  EXPECT_EQ(check_at(eval, s.x), "");

  dno::SegmentObjective<double> mouth(scene, s.identity, s.decode_tfm(), dno::Objective::Human, only_mouth,
                                      goals, &plan);
  Evaluation m{mouth, s.input(), {}, {}, {}};
  const double before = m(s.x);
  EXPECT_EQ(before, m.terms[dno::kMouth]);
  double norm2 = 0;
  for (int64_t f = 0; f < P; ++f)
    for (int64_t i = 0; i < D; ++i) {
      const double g = m.grad[f * D + i];
      norm2 += g * g;
      const int64_t joint = (i - repr::kPoses.begin) / 6;
      const bool bends = i >= repr::kPoses.begin && i < repr::kPoses.end() &&
                         std::find(losses::kMouthBendJoints.begin(), losses::kMouthBendJoints.end(),
                                   int(joint)) != losses::kMouthBendJoints.end();
      if (!bends) {
        ASSERT_EQ(g, 0) << "feature " << i << " of frame " << f;
      }
    }
  ASSERT_GT(norm2, 0);
  std::vector<double> step = s.x;
  for (size_t i = 0; i < step.size(); ++i) step[i] -= 1e-3 / std::sqrt(norm2) * m.grad[i];
  EXPECT_LT(m(step), before);
}

// A plan released from the segment's third frame on (dno::release_hands): no contact labels there,
// the release term in the terms, and the gradient still checks.
TEST(GradObjective, AReleasedPlanDropsItsContactsAndKeepsTheGradient) {
  ObjectiveSetup s(geometry::Table::canonical());
  const dno::LossScene scene(s.body, s.box, low_table(), 1);
  dno::ContactPlan plan = human_setup(s);
  dno::release_hands(plan, C + 2);
  ASSERT_EQ(plan.release.size(), size_t(C + P));
  for (int64_t f = 0; f < C + P; ++f) {
    EXPECT_EQ(plan.release[size_t(f)], f >= C + 2 ? losses::kReleaseBoth : 0) << f;
    const float* c = plan.contacts.data() + f * A;
    if (f >= C + 2) {
      EXPECT_EQ(*std::max_element(c, c + A), 0.0f) << f;
    }
  }
  const std::vector<losses::GoalPose> goals;
  dno::SegmentObjective<double> objective(scene, s.identity, s.decode_tfm(), dno::Objective::Human, {}, goals, &plan);
  Evaluation eval{objective, s.input(), {}, {}, {}};
  eval(s.x);
  EXPECT_GT(eval.terms[dno::kContact], 0) << "the segment's first two frames still have contact";
  EXPECT_GE(eval.terms[dno::kRelease], 0);
  EXPECT_EQ(std::string(dno::term_name(dno::kRelease)), "release");
  EXPECT_EQ(check_at(eval, s.x), "");
}

// The contact refit (dno/contact_refit.h) rewrites the plan's active points of the segment, only
// from the refit call on, with reachable template vertices; its points are constants of the
// backward, and a refit at the same body gives the same points, so the gradient check holds there.
TEST(GradObjective, ContactRefitRewritesThePlansActivePointsAndKeepsTheGradient) {
  ObjectiveSetup s(geometry::Table::canonical());
  const dno::LossScene scene(s.body, s.box, low_table(), 1);
  dno::ContactPlan plan = human_setup(s);
  const dno::ContactPlan before = plan;
  const std::vector<losses::GoalPose> goals;
  dno::SegmentObjective<double> objective(scene, s.identity, s.decode_tfm(), dno::Objective::Human, {}, goals,
                                          &plan,
                                          /*refit_every=*/1);
  Evaluation eval{objective, s.input(), {}, {}, {}};
  eval(s.x);
  EXPECT_EQ(plan.local_points, before.local_points) << "the first call of a segment does not refit";
  EXPECT_EQ(objective.refits(), 0);
  const double fixed_contact = eval.terms[dno::kContact];
  eval(s.x);
  EXPECT_NE(eval.terms[dno::kContact], fixed_contact) << "the refit changed the targets";
  EXPECT_EQ(objective.refits(), 1);
  const std::vector<float>& reachable = scene.contact_vertices;
  const auto is_reachable = [&](const float* p) {
    for (size_t v = 0; v < reachable.size(); v += 3)
      if (std::equal(p, p + 3, reachable.begin() + v)) return true;
    return false;
  };
  int64_t moved = 0;
  for (int64_t f = 0; f < C + P; ++f)
    for (int a = 0; a < A; ++a) {
      const int64_t i = (f * A + a) * 3;
      const bool changed = !std::equal(plan.local_points.begin() + i, plan.local_points.begin() + i + 3,
                                       before.local_points.begin() + i);
      if (f < C || a >= A / 2) {
        EXPECT_FALSE(changed) << "frame " << f << " anchor " << a << ": not the segment's, or not active";
      } else {
        moved += changed;
        EXPECT_TRUE(is_reachable(plan.local_points.data() + i)) << "frame " << f << " anchor " << a;
      }
    }
  EXPECT_GT(moved, 0);
  const std::vector<float> refit = plan.local_points;
  eval(s.x);
  EXPECT_EQ(plan.local_points, refit) << "a refit at the same body gives the same points";
  EXPECT_EQ(check_at(eval, s.x), "");
}

// Samples are independent: a batch of two gives each sample's losses, terms and gradient as two
// single-sample calls do (strides of every [B, L, ...] buffer, both objectives), and each sample's
// contact refit as alone.
TEST(GradObjective, BatchOfTwoEqualsTwoSingleSamples) {
  ObjectiveSetup s(geometry::Table::canonical());
  const dno::LossScene scene(s.body, s.box, low_table(), 1);
  std::vector<double> x2 = s.x;  // sample 1: another noise draw
  nn::Rng rng(11);
  for (double& v : x2) v += 0.01 * rng.normal();
  const std::vector<double> xs[2] = {s.x, x2};
  std::vector<float> features((C + P) * D);
  for (int64_t f = 0; f < C + P; ++f)
    for (int64_t i = 0; i < D; ++i)
      features[f * D + i] = f < C ? float(s.history[f * D + i]) : float(s.x[(f - C) * D + i]);
  dno::ContactPlan one =
      dno::plan_from_features(CView<float>(features.data(), {1, C + P, D}), s.decode_tfm(), s.identity);
  dno::ContactPlan two = one;  // the same plan for both samples
  two.batch = 2;
  for (auto* v : {&two.object_rot, &two.object_trans, &two.contacts, &two.local_points}) v->insert(v->end(), v->begin(), v->end());
  const std::vector<float> tfm2 = [&] {
    std::vector<float> t = s.tfm;
    t.insert(t.end(), s.tfm.begin(), s.tfm.end());
    return t;
  }();
  const std::vector<double> hist2 = [&] {
    std::vector<double> h = s.history;
    h.insert(h.end(), s.history.begin(), s.history.end());
    return h;
  }();
  dno::GoalTarget goal{5, {0.2, 0.5, 0.9}, std::nullopt};
  for (dno::Objective kind : {dno::Objective::Object, dno::Objective::Human, dno::Objective::Both}) {
    SCOPED_TRACE(static_cast<int>(kind));
    const std::vector<losses::GoalPose> g1 = dno::job_goals(CView<float>(s.start.features.data(), {1, C, D}),
                                                            s.decode_tfm(), s.identity, C + P, {goal});
    std::vector<float> prefix2(s.start.features);
    prefix2.insert(prefix2.end(), s.start.features.begin(), s.start.features.end());
    const std::vector<losses::GoalPose> g2 = dno::job_goals(CView<float>(prefix2.data(), {2, C, D}),
                                                            CView<float>(tfm2.data(), {2, 4, 4}), s.identity, C + P, {goal});
    dno::SegmentObjective<double> single(scene, s.identity, s.decode_tfm(), kind, {}, g1, &one);
    dno::SegmentObjective<double> batch(scene, s.identity, CView<float>(tfm2.data(), {2, 4, 4}), kind, {}, g2, &two);
    std::vector<double> x(2 * P * D), d2(2 * P * D), l2, t2;
    std::copy(xs[0].begin(), xs[0].end(), x.begin());
    std::copy(xs[1].begin(), xs[1].end(), x.begin() + P * D);
    batch(CView<double>(x.data(), {2, P, D}), {0, C, {}, {}, CView<double>(hist2.data(), {2, C + P, D})}, l2, t2,
          View<double>(d2.data(), {2, P, D}));
    for (int b = 0; b < 2; ++b) {
      std::vector<double> d1(P * D), l1, t1;
      single(CView<double>(xs[b].data(), {1, P, D}), s.input(), l1, t1, View<double>(d1.data(), {1, P, D}));
      EXPECT_NEAR(l2[b], l1[0], 1e-12 * (1 + std::abs(l1[0]))) << "sample " << b;
      for (int t = 0; t < dno::kTerms; ++t) EXPECT_NEAR(t2[b * dno::kTerms + t], t1[t], 1e-12 * (1 + std::abs(t1[t])));
      double worst = 0, scale = 0;
      for (int64_t i = 0; i < P * D; ++i) {
        worst = std::max(worst, std::abs(d2[b * P * D + i] - d1[i]));
        scale = std::max(scale, std::abs(d1[i]));
      }
      EXPECT_LE(worst, 1e-12 * (1 + scale)) << "sample " << b;
      EXPECT_GT(scale, 0);
    }
  }
  // The contact refit in a batch: each sample's points come from its own hand, as when alone.
  std::vector<double> x(2 * P * D), d2(2 * P * D), l2, t2;
  std::copy(xs[0].begin(), xs[0].end(), x.begin());
  std::copy(xs[1].begin(), xs[1].end(), x.begin() + P * D);
  // A sphere of 642 vertices, so that the two hands' refit points can differ (the box has 8).
  const dno::LossScene round(s.body, icosphere(0.04f, 3), low_table(), 1);
  const std::vector<losses::GoalPose> none;
  dno::ContactPlan refit2 = two;
  dno::SegmentObjective<double> batch(round, s.identity, CView<float>(tfm2.data(), {2, 4, 4}), dno::Objective::Human,
                                      {}, none, &refit2, /*refit_every=*/1);
  for (int call = 0; call < 2; ++call)  // the second call refits
    batch(CView<double>(x.data(), {2, P, D}), {0, C, {}, {}, CView<double>(hist2.data(), {2, C + P, D})}, l2, t2,
          View<double>(d2.data(), {2, P, D}));
  const int64_t per = one.frames * A * 3;
  for (int b = 0; b < 2; ++b) {
    dno::ContactPlan mine = one;
    dno::SegmentObjective<double> single(round, s.identity, s.decode_tfm(), dno::Objective::Human, {}, none, &mine, 1);
    std::vector<double> d1(P * D), l1, t1;
    for (int call = 0; call < 2; ++call)
      single(CView<double>(xs[b].data(), {1, P, D}), s.input(), l1, t1, View<double>(d1.data(), {1, P, D}));
    EXPECT_NE(mine.local_points, one.local_points) << "sample " << b << ": the refit moved points";
    EXPECT_TRUE(std::equal(mine.local_points.begin(), mine.local_points.end(), refit2.local_points.begin() + b * per))
        << "sample " << b;
    EXPECT_NEAR(l2[b], l1[0], 1e-12 * (1 + std::abs(l1[0]))) << "sample " << b;
  }
  EXPECT_FALSE(std::equal(refit2.local_points.begin(), refit2.local_points.begin() + per,
                          refit2.local_points.begin() + per))
      << "the two hands gave the same points: the comparison above proves nothing";
}

// Phase 3's refit (RefitTargets::NearestToHand): each active anchor's new point is the reachable
// template vertex nearest to that anchor itself, not to the plan's layout carried by the hand.
TEST(GradObjective, NearestToHandRefitPutsEachActiveAnchorOnItsOwnNearestVertex) {
  ObjectiveSetup s(geometry::Table::canonical());
  const dno::LossScene round(s.body, icosphere(0.04f, 3), low_table(), 1);
  const dno::ContactPlan start = human_setup(s);
  // The anchors of the segment's body (world), as the objective poses it.
  std::vector<float> features(s.history.begin(), s.history.end());
  for (int64_t i = 0; i < P * D; ++i) features[C * D + i] = float(s.x[i]);
  const body::SkinSet anchor_set(s.body, std::vector<int32_t>(s.body.anchors.begin(), s.body.anchors.end()));
  const std::vector<float> anchors =
      repr::world_motion(CView<float>(features.data(), {C + P, D}), CView<float>(s.tfm.data(), {4, 4}),
                         s.identity, s.body, &anchor_set)
          .vertices;
  const CView<float> tmpl = round.contact_view();
  // How much farther the plan's point of an active anchor is than the anchor's nearest vertex (m).
  const auto worst_excess = [&](const dno::ContactPlan& plan) {
    double worst = 0;
    for (int64_t f = C; f < C + P; ++f)
      for (int a = 0; a < A / 2; ++a) {
        const float* x = anchors.data() + (f * A + a) * 3;
        const float *r = plan.object_rot.data() + f * 9, *t = plan.object_trans.data() + f * 3;
        const auto dist = [&](const float* q) {  // anchor to the rest-frame point q, posed
          const geometry::Vec3d w = geometry::posed_point(r, t, q);
          return std::hypot(w[0] - x[0], w[1] - x[1], w[2] - x[2]);
        };
        const double best = dist(tmpl.data + 3 * losses::nearest_rest_vertex(x, r, t, tmpl));
        worst = std::max(worst, dist(plan.local_points.data() + (f * A + a) * 3) - best);
      }
    return worst;
  };
  const std::vector<losses::GoalPose> none;
  for (dno::RefitTargets rule : {dno::RefitTargets::NearestToHand, dno::RefitTargets::PlanLayout}) {
    dno::ContactPlan plan = start;
    dno::SegmentObjective<double> objective(round, s.identity, s.decode_tfm(), dno::Objective::Human, {},
                                            none, &plan, /*refit_every=*/1, rule);
    Evaluation eval{objective, s.input(), {}, {}, {}};
    eval(s.x);
    eval(s.x);  // the refit
    ASSERT_EQ(objective.refits(), 1);
    if (rule == dno::RefitTargets::NearestToHand)
      EXPECT_LT(worst_excess(plan), 1e-5) << "every active anchor's point is its nearest vertex";
    else
      EXPECT_GT(worst_excess(plan), 1e-3) << "the layout's points are not: the check above can fail";
  }
}

// Phase 3 (dno/grasp_refine.h) changes only the arms' and fingers' rotations of the generated
// frames, and brings the active anchors to the object's surface.
TEST(GradObjective, GraspRefineMovesOnlyTheArmsAndFingersOntoTheSurface) {
  ObjectiveSetup s(geometry::Table::canonical());
  const dno::LossScene round(s.body, icosphere(0.04f, 3), low_table(), 1);
  dno::ContactPlan plan = human_setup(s);
  diffusion::Rollout<float> r;
  r.batch = 1, r.frames = C + P, r.segments = 1;
  r.features.assign(s.history.begin(), s.history.end());
  for (int64_t i = 0; i < P * D; ++i) r.features[C * D + i] = float(s.x[i]);
  const std::vector<float> before = r.features;
  dno::GraspRefineOptions o;
  o.steps = 40, o.refit_every = 10;
  const std::vector<losses::GoalPose> none;
  int64_t reports = 0;
  const dno::GraspRefineHooks hooks{[&](const dno::DnoStep&, const std::vector<double>& terms) {
                                      ++reports;
                                      EXPECT_EQ(terms.size(), size_t(dno::kTerms));
                                    },
                                    {}};
  const dno::GraspRefineReport done =
      dno::refine_grasp(r, C, round, s.identity, s.decode_tfm(), {}, none, plan, o, hooks);
  EXPECT_EQ(done.refits, 3);
  EXPECT_EQ(done.held_frames, 0) << "every frame has active anchors";
  EXPECT_EQ(reports, 40);
  int64_t changed = 0;
  for (int64_t f = 0; f < C + P; ++f)
    for (int64_t c = 0; c < D; ++c) {
      const bool moved = r.features[f * D + c] != before[f * D + c];
      if (f < C || !dno::grasp_refine_column(c))
        EXPECT_FALSE(moved) << "frame " << f << " column " << c;
      else
        changed += moved;
    }
  EXPECT_GT(changed, 0);
  EXPECT_FALSE(dno::grasp_refine_column(repr::kPoses.begin + 6 * body::kHead));
  EXPECT_TRUE(dno::grasp_refine_column(repr::kPoses.begin + 6 * body::kRightWrist + 5));
  // The active anchors come nearer the sphere's surface (a figure the targets do not enter).
  const body::SkinSet anchor_set(s.body, std::vector<int32_t>(s.body.anchors.begin(), s.body.anchors.end()));
  const auto surface_distance = [&](const std::vector<float>& features) {
    const std::vector<float> x =
        repr::world_motion(CView<float>(features.data(), {C + P, D}), CView<float>(s.tfm.data(), {4, 4}),
                           s.identity, s.body, &anchor_set)
            .vertices;
    double sum = 0;
    int64_t n = 0;
    for (int64_t f = C; f < C + P; ++f)
      for (int a = 0; a < A / 2; ++a, ++n) {
        const float *p = x.data() + (f * A + a) * 3, *t = plan.object_trans.data() + f * 3;
        sum += std::abs(std::hypot(p[0] - t[0], p[1] - t[1], p[2] - t[2]) - 0.04);
      }
    return sum / double(n);
  };
  const double d0 = surface_distance(before), d1 = surface_distance(r.features);
  EXPECT_LT(d1, 0.8 * d0) << d0 << " m -> " << d1 << " m";
}

}  // namespace
}  // namespace hoidini::test
