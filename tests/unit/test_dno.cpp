// The DNO optimiser (dno/optimizer.h) on small synthetic tasks: the learning-rate schedule of spec
// 9.3, the decorrelation regulariser's scale, a task loss that falls, samples independent of their
// batch, identical reruns, the loss stop and cancellation within one iteration; the pieces of phase 2
// beside it: reachable template vertices, the hand-shaped contact refit, the object's rest and its
// setting down before a release, the grasp lent to a plan that moves the object unheld, the second
// hand's mirror grasp.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>

#include "body/skeleton.h"
#include "diffusion/sampler.h"
#include "dno/contact_hold.h"
#include "dno/contact_refit.h"
#include "dno/decorrelation.h"
#include "dno/object_rest.h"
#include "dno/objective.h"
#include "dno/optimizer.h"
#include "dno/pipeline.h"
#include "dno/second_hand.h"
#include "dno/unheld_grasp.h"
#include "geometry/mesh_io.h"
#include "losses/contact.h"
#include "repr/features.h"
#include "support/assets.h"
#include "support/meshes.h"

namespace hoidini::test {
namespace {

using nn::CView;
using nn::View;

TEST(Dno, LearningRateFollowsTheSpecExamples) {
  // Spec 9.3: N = 350, W = 20, lr = 0.9.
  const std::pair<int64_t, double> expect[] = {{0, 0.0},    {10, 0.449}, {20, 0.893},
                                               {100, 0.731}, {175, 0.45}, {250, 0.169}};
  for (const auto& [step, lr] : expect) EXPECT_NEAR(0.9 * dno::lr_factor(step, 350, 20), lr, 1e-3) << step;
  EXPECT_LT(0.9 * dno::lr_factor(349, 350, 20), 1e-4);
}

TEST(Dno, DecorrelationPenalisesSmoothNoiseNotWhiteNoise) {
  const int64_t L = 128, C = 64;
  std::vector<float> flat(L * C, 1.f), white(L * C);
  nn::Rng rng(3), pad(4);
  for (auto& v : white) v = static_cast<float>(rng.normal());
  // Constant in time: every level's mean product is 1, seven levels (128 ... 2).
  EXPECT_NEAR(dno::decorrelation<float>(CView<float>(flat.data(), {L, C}), pad), 7.0, 1e-9);
  EXPECT_LT(dno::decorrelation<float>(CView<float>(white.data(), {L, C}), pad), 1e-3);
}

// Per-sample squared distance to a target, as a stand-in for the chain + losses.
struct Quadratic {
  std::vector<float> target;  // [B, P, F]
  int calls = 0;
  void operator()(CView<float> z, std::vector<double>& losses, View<float> grad) {
    ++calls;
    const int64_t B = z.shape[0], per = z.numel() / B;
    for (int64_t b = 0; b < B; ++b) {
      double l = 0;
      for (int64_t k = b * per; k < (b + 1) * per; ++k) {
        const double d = double(z.data[k]) - target[k];
        l += d * d;
        grad.data[k] = static_cast<float>(2 * d);
      }
      losses.push_back(l);
    }
  }
};

struct Problem {
  std::vector<float> z0;
  Quadratic task;
  nn::Shape shape;
  Problem(int64_t B, uint64_t seed) : shape{B, 16, 8} {
    nn::Rng rng(seed);
    z0.resize(shape.numel());
    task.target.resize(shape.numel());
    for (int64_t i = 0; i < shape.numel(); ++i) {
      z0[i] = static_cast<float>(rng.normal());
      task.target[i] = static_cast<float>(rng.normal());
    }
  }
  dno::DnoResult<float> run(const dno::DnoOptions& o, const dno::DnoHooks& h = {}) {
    return dno::optimize<float>(CView<float>(z0.data(), shape), std::ref(task), o, h);
  }
};

dno::DnoOptions small_options() {
  dno::DnoOptions o;
  o.steps = 150;
  o.lr = 0.05;
  o.warmup = 10;
  o.seed = 7;
  return o;
}

TEST(Dno, TaskLossFallsAndSamplesDoNotDependOnTheirBatch) {
  Problem two(2, 1);
  std::vector<double> first, last;
  const auto r2 = two.run(small_options(), {[&](const dno::DnoStep& s) {
                            if (s.step == 1) first = s.task;
                            last = s.task;
                          },
                                            {}});
  EXPECT_EQ(r2.steps_run, 150);
  for (int b = 0; b < 2; ++b) EXPECT_LT(last[b], 0.05 * first[b]) << b;

  // The same two samples with a third appended: bit-identical results for the first two.
  Problem three(3, 1);
  std::copy(two.z0.begin(), two.z0.end(), three.z0.begin());
  std::copy(two.task.target.begin(), two.task.target.end(), three.task.target.begin());
  const auto r3 = three.run(small_options());
  EXPECT_EQ(std::memcmp(r3.z.data(), r2.z.data(), sizeof(float) * r2.z.size()), 0);
  // And a rerun is identical.
  Problem again(2, 1);
  EXPECT_EQ(again.run(small_options()).z, r2.z);
}

TEST(Dno, LossStopEndsBeforeTheUpdate) {
  Problem p(2, 2);
  dno::DnoOptions o = small_options();
  o.loss_stop = 1e9;
  const auto r = p.run(o);
  EXPECT_EQ(r.steps_run, 0);
  EXPECT_EQ(r.z, p.z0);
  EXPECT_EQ(p.task.calls, 1);
}

TEST(Dno, CancelReturnsWithinOneIteration) {
  Problem p(1, 3);
  int steps = 0;
  const dno::DnoHooks hooks{[&](const dno::DnoStep&) { ++steps; }, [&] { return steps >= 3; }};
  EXPECT_THROW(p.run(small_options(), hooks), diffusion::Cancelled);
  EXPECT_EQ(steps, 3);
  EXPECT_EQ(p.task.calls, 3);
}

TEST(Dno, BadOptionsAreRefused) {
  Problem p(1, 4);
  dno::DnoOptions o = small_options();
  o.steps = 0;
  EXPECT_THROW(p.run(o), Error);
  o = small_options();
  o.lr = -1;
  EXPECT_THROW(p.run(o), Error);
}

TEST(Dno, ReachableVerticesLeaveOutACavity) {
  // A closed box: every vertex is reachable.
  const geometry::Mesh box = box_mesh({0.05f, 0.04f, 0.03f});
  EXPECT_EQ(dno::reachable_vertices(box), box.vertices);
  // The library mug (outer radius 41 mm, a 4.5 mm wall, a 7 mm floor, a handle on +x): its inner wall
  // and the cavity's floor are left out, the outer wall and the bottom kept.
  const geometry::Mesh mug = geometry::load_mesh(std::string(HOIDINI_SOURCE_DIR) + "/assets/objects/mug.ply").mesh;
  const std::vector<float> kept = dno::reachable_vertices(mug);
  const geometry::Bounds b = geometry::bounds(mug);
  const double cx = b.lo[0] + 0.041, cy = 0;  // the cup's axis
  int64_t inner = 0, outer = 0, kept_inner = 0, kept_outer = 0;
  const auto count = [&](const float* p, int64_t& in, int64_t& out) {
    const double r = std::hypot(p[0] - cx, p[1] - cy);
    if (p[2] > 0.02 && p[2] < 0.08 && p[0] < cx) {  // the wall away from the handle
      in += r < 0.038;
      out += r > 0.040;
    }
  };
  for (int64_t v = 0; v < mug.num_vertices(); ++v) count(mug.vertex(v), inner, outer);
  for (size_t v = 0; v < kept.size() / 3; ++v) count(kept.data() + 3 * v, kept_inner, kept_outer);
  ASSERT_GT(inner, 50);
  ASSERT_GT(outer, 50);
  EXPECT_EQ(kept_inner, 0);
  EXPECT_GT(kept_outer, 0.9 * double(outer));
}

TEST(Dno, ContactRefitCarriesTheHandsLayoutOntoThePlan) {
  const geometry::Mesh sphere = icosphere(0.05f, 3);
  const CView<float> verts = sphere.vertex_view();
  const int A = body::kAnchors;
  // The object's pose: about z by 0.6 rad, then moved.
  const double c = std::cos(0.6), s = std::sin(0.6);
  const std::vector<float> rot = {float(c), float(-s), 0, float(s), float(c), 0, 0, 0, 1},
                           trans = {0.3f, -0.2f, 0.8f};
  const auto world = [&](const float* p, float* out) {
    for (int i = 0; i < 3; ++i)
      out[i] = rot[3 * i] * p[0] + rot[3 * i + 1] * p[1] + rot[3 * i + 2] * p[2] + trans[i];
  };
  std::vector<float> contacts(A, 0.1f), snapped(A * 3, 0.f), anchors(A * 3, 0.f), local(A * 3, 7.f);
  // Left hand: five active anchors whose snapped targets are template vertices, and a hand holding
  // exactly that layout, turned by 0.9 rad about (0.3, 0.5, 0.8) and moved 23 cm.
  const int left[5] = {3, 10, 50, 77, 120};
  const Eigen::Matrix3f turn =
      Eigen::AngleAxisf(0.9f, Eigen::Vector3f(0.3f, 0.5f, 0.8f).normalized()).matrix();
  for (int k = 0; k < 5; ++k) {
    contacts[k] = 0.9f;
    world(verts.data + 3 * left[k], snapped.data() + 3 * k);
    const Eigen::Vector3f moved =
        turn * Eigen::Map<Eigen::Vector3f>(snapped.data() + 3 * k) + Eigen::Vector3f(0.1f, 0.2f, -0.05f);
    std::copy_n(moved.data(), 3, anchors.data() + 3 * k);
  }
  // Right hand: two active anchors (too few for a rotation): the pair turned 90 degrees about z
  // around its midpoint is only moved, so each lands on the vertex nearest to itself.
  const int right[2] = {200, 260};
  float mid[3];
  for (int k = 0; k < 2; ++k) {
    contacts[30 + k] = 0.9f;
    world(verts.data + 3 * right[k], snapped.data() + 3 * (30 + k));
  }
  for (int i = 0; i < 3; ++i) mid[i] = 0.5f * (snapped[90 + i] + snapped[93 + i]);
  for (int k = 0; k < 2; ++k) {
    const float* q = snapped.data() + 3 * (30 + k);
    float* p = anchors.data() + 3 * (30 + k);
    p[0] = mid[0] - (q[1] - mid[1]), p[1] = mid[1] + (q[0] - mid[0]), p[2] = q[2];
  }
  dno::refit_contact_points<float>(
      View<float>(local.data(), {1, A, 3}), CView<float>(anchors.data(), {1, A, 3}),
      CView<float>(snapped.data(), {1, A, 3}), CView<float>(contacts.data(), {1, A}),
      CView<float>(rot.data(), {1, 3, 3}), CView<float>(trans.data(), {1, 3}), verts);
  for (int k = 0; k < 5; ++k)
    for (int i = 0; i < 3; ++i)
      EXPECT_EQ(local[3 * k + i], verts.data[3 * left[k] + i]) << "left anchor " << k;
  for (int k = 0; k < 2; ++k) {
    const float* p = anchors.data() + 3 * (30 + k);
    double rest[3];
    for (int i = 0; i < 3; ++i)  // R^T (p - t)
      rest[i] = rot[i] * (p[0] - trans[0]) + rot[3 + i] * (p[1] - trans[1]) + rot[6 + i] * (p[2] - trans[2]);
    const int64_t want = losses::nearest_vertex(rest, verts);
    EXPECT_NE(want, right[k]);  // the refit moved it
    for (int i = 0; i < 3; ++i)
      EXPECT_EQ(local[3 * (30 + k) + i], verts.data[3 * want + i]) << "right anchor " << k;
  }
  // Inactive anchors keep their points.
  for (int a = 0; a < A; ++a)
    if (contacts[a] < 0.5f) {
      for (int i = 0; i < 3; ++i) EXPECT_EQ(local[3 * a + i], 7.f);
    }
}

// Phase 3's hold (dno/contact_hold.h): lifted generated frames without an active anchor take the
// contacts and points of the nearest frame with one (the earlier on ties); frames at table height,
// the prefix and frames that have contact stay; a sample without any contact is left alone.
TEST(Dno, ContactHoldGivesLiftedFramesTheNearestGrasp) {
  const geometry::Mesh box = cube_mesh(0.03f);
  const geometry::Table table = geometry::Table::canonical();
  const int64_t B = 2, F = 12, A = body::kAnchors, first = 2;
  const float top = 0.75f + 0.03f;  // the box's centre when it rests on the table
  dno::ContactPlan plan;
  plan.batch = B, plan.frames = F;
  plan.contacts.assign(B * F * A, 0.1f);
  plan.object_rot.resize(B * F * 9);
  plan.object_trans.resize(B * F * 3);
  plan.local_points.resize(B * F * A * 3);
  for (int64_t r = 0; r < B * F; ++r) {
    const int64_t f = r % F;
    std::copy_n(std::array<float, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1}.data(), 9, plan.object_rot.begin() + 9 * r);
    // Lifted 5 cm in frames 1..9 but frame 3, which is at table height off the footprint (x = 2 m).
    const float x = f == 3 ? 2.f : 0.f, z = f == 3 || f >= 10 ? top : top + 0.05f;
    std::copy_n(std::array<float, 3>{x, 0.65f, z}.data(), 3, plan.object_trans.begin() + 3 * r);
    for (int64_t i = 0; i < A * 3; ++i) plan.local_points[r * A * 3 + i] = float(r) + 1e-3f * float(i);
  }
  for (int64_t f : {4, 5, 6, 10}) plan.contacts[f * A + 7] = 0.9f;  // sample 0 only
  const dno::ContactPlan before = plan;
  EXPECT_EQ(dno::hold_lifted_frames(plan, first, box, table), 5);
  // Sample 0: frames 2 and 3 take frame 4's grasp, 7 and 8 frame 6's (8 is a tie with 10), 9 frame 10's.
  const std::map<int64_t, int64_t> source = {{2, 4}, {3, 4}, {7, 6}, {8, 6}, {9, 10}};
  for (int64_t r = 0; r < B * F; ++r) {
    const auto it = r < F ? source.find(r) : source.end();
    const int64_t from = it == source.end() ? r : it->second;
    for (int64_t a = 0; a < A; ++a)
      EXPECT_EQ(plan.contacts[r * A + a], before.contacts[from * A + a]) << "row " << r;
    for (int64_t i = 0; i < A * 3; ++i)
      ASSERT_EQ(plan.local_points[r * A * 3 + i], before.local_points[from * A * 3 + i]) << "row " << r;
  }
  EXPECT_EQ(plan.object_trans, before.object_trans);
  EXPECT_THROW(dno::hold_lifted_frames(plan, F + 1, box, table), Error);
}

// A gap in a hand-over: a lifted frame without contact takes the nearest grasp for the hand that still
// holds, not for the one the plan has released there.
TEST(Dno, ContactHoldLeavesAReleasedHandClear) {
  const geometry::Mesh box = cube_mesh(0.03f);
  const geometry::Table table = geometry::Table::canonical();
  const int64_t F = 4, A = body::kAnchors;
  dno::ContactPlan plan;
  plan.batch = 1, plan.frames = F;
  plan.contacts.assign(F * A, 0.f);
  plan.object_rot.resize(F * 9);
  plan.object_trans.resize(F * 3);
  plan.local_points.assign(F * A * 3, 0.f);
  for (int64_t f = 0; f < F; ++f) {
    std::copy_n(std::array<float, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1}.data(), 9, plan.object_rot.begin() + 9 * f);
    std::copy_n(std::array<float, 3>{0.f, 0.65f, 0.88f}.data(), 3, plan.object_trans.begin() + 3 * f);
  }
  plan.contacts[1 * A + 2] = plan.contacts[1 * A + 32] = 0.9f;  // frame 1: both hands hold
  plan.release.assign(F, 0);
  plan.release[2] = losses::kReleaseRight;                     // frame 2: no label, the right hand let go
  EXPECT_EQ(dno::hold_lifted_frames(plan, 1, box, table), 2);  // frames 2 and 3
  EXPECT_EQ(plan.contacts[2 * A + 2], 0.9f) << "the left hand holds on";
  EXPECT_EQ(plan.contacts[2 * A + 32], 0.f) << "the released right hand stays clear";
  EXPECT_EQ(plan.contacts[3 * A + 32], 0.9f) << "frame 3 releases nothing";
}

// The hold's second rule: in a run of lifted frames a hand holds, a frame with fewer than half of the
// run's fullest grasp takes that hand's grasp from the nearest frame with at least half; the other
// hand, frames with half or more, frames before `first` and frames the plan releases for that hand
// stay.
TEST(Dno, ContactHoldKeepsTheFullGraspWhereTheLabelsThinOut) {
  const geometry::Mesh box = cube_mesh(0.03f);
  const geometry::Table table = geometry::Table::canonical();
  const int64_t F = 14, A = body::kAnchors, first = 2;
  dno::ContactPlan plan;
  plan.batch = 1, plan.frames = F;
  plan.contacts.assign(F * A, 0.f);
  plan.object_rot.resize(F * 9);
  plan.object_trans.resize(F * 3);
  plan.local_points.resize(F * A * 3);
  for (int64_t f = 0; f < F; ++f) {
    std::copy_n(std::array<float, 9>{1, 0, 0, 0, 1, 0, 0, 0, 1}.data(), 9, plan.object_rot.begin() + 9 * f);
    std::copy_n(std::array<float, 3>{0.f, 0.65f, 0.78f + 0.1f}.data(), 3, plan.object_trans.begin() + 3 * f);
    for (int64_t i = 0; i < A * 3; ++i) plan.local_points[f * A * 3 + i] = float(f) + 1e-3f * float(i);
  }
  // The right hand: 2 anchors at frames 0..2, 8 at 3..6, 4 at 7, 2 at 8..13; the left hand 1 at 5..13.
  const auto right = [&](int64_t f, int n) {
    for (int k = 0; k < n; ++k) plan.contacts[f * A + 30 + k] = 0.9f;
  };
  for (int64_t f = 0; f < F; ++f) right(f, f < 3 ? 2 : f < 7 ? 8 : f == 7 ? 4 : 2);
  for (int64_t f = 5; f < F; ++f) plan.contacts[f * A + 3] = 0.9f;
  plan.release.assign(F, 0);
  plan.release[13] = losses::kReleaseRight;  // the right hand lets go at the last frame
  const dno::ContactPlan before = plan;
  EXPECT_EQ(dno::hold_lifted_frames(plan, first, box, table), 1 + 5);  // frame 2; frames 8..12
  // Frame 2 takes frame 3's right-hand grasp; frames 8..12 frame 7's (half the fullest is firm).
  const std::map<int64_t, int64_t> source = {{2, 3}, {8, 7}, {9, 7}, {10, 7}, {11, 7}, {12, 7}};
  for (int64_t f = 0; f < F; ++f) {
    const auto it = source.find(f);
    for (int64_t a = 0; a < A; ++a) {
      const int64_t from = a >= 30 && it != source.end() ? it->second : f;
      EXPECT_EQ(plan.contacts[f * A + a], before.contacts[from * A + a]) << "frame " << f << " anchor " << a;
      for (int i = 0; i < 3; ++i)
        ASSERT_EQ(plan.local_points[(f * A + a) * 3 + i], before.local_points[(from * A + a) * 3 + i])
            << "frame " << f << " anchor " << a;
    }
  }
}
TEST(Dno, ModesParseByName) {
  for (dno::Mode m : dno::kModes) EXPECT_EQ(dno::find_mode(dno::mode_name(m)), m);
  EXPECT_FALSE(dno::find_mode("fast").has_value());
  EXPECT_EQ(dno::mode_names(), "hoidini, inference_only, phase2_only, single_phase, nn_contacts, classifier_guidance");
}

// A 6 x 6 x 10 cm box with its base at z = 0, as the library's objects stand.
geometry::Mesh standing_box() {
  geometry::Mesh m = box_mesh({0.03f, 0.03f, 0.05f});
  for (size_t i = 2; i < m.vertices.size(); i += 3) m.vertices[i] += 0.05f;
  return m;
}

// A plan of F frames of sample 0 with identity rotations, the translations made by at(f) and every
// contact value `contact`.
dno::ContactPlan box_plan(int64_t F, float contact, const std::function<std::array<float, 3>(int64_t)>& at) {
  dno::ContactPlan plan;
  plan.batch = 1, plan.frames = F;
  plan.contacts.assign(F * body::kAnchors, contact);
  plan.local_points.assign(F * body::kAnchors * 3, 0.f);
  for (int64_t f = 0; f < F; ++f) {
    plan.object_rot.insert(plan.object_rot.end(), {1, 0, 0, 0, 1, 0, 0, 0, 1});
    const std::array<float, 3> t = at(f);
    plan.object_trans.insert(plan.object_trans.end(), t.begin(), t.end());
  }
  return plan;
}

// dno::rest_object on a plan whose untouched box drifts 1 cm at table height, is lifted, and lands
// 3 mm into the top and slides on: it rests at its start until the lift, the lift blends in without
// a jump, and after landing it stays where it landed, on the top; write_plan_object puts the poses
// into features that decode to them.
TEST(Dno, TheObjectRestsUntilTheHandMovesItAndAfterItIsReleased) {
  const geometry::Mesh box = standing_box();
  const geometry::Table table = geometry::Table::canonical();
  const int64_t F = 60, C = 5;
  dno::ContactPlan plan = box_plan(F, 0.f, [&](int64_t f) {
    float x = 0.1f, y = 0.5f, z = 0.75f;
    if (f >= C) x += 0.01f * float(std::min<int64_t>(f - C, 15)) / 15;  // the drift
    if (f >= 20 && f < 40) z += 0.1f * float(std::sin(M_PI * double(f - 20) / 20));  // the lift
    if (f >= 40) z -= 0.003f, y += 0.002f * float(f - 40);  // sunk, sliding
    return std::array<float, 3>{x, y, z};
  });
  const dno::ContactPlan before = plan;
  const std::vector<uint8_t> changed = dno::rest_object(plan, C, box, table);
  const auto t = [&](const dno::ContactPlan& p, int64_t f, int k) { return p.object_trans[3 * f + k]; };
  for (int64_t f = 0; f < C; ++f) EXPECT_FALSE(changed[f]) << "the start stays";
  for (int64_t f = C; f < 21 + dno::kGraspFrames; ++f) {  // resting until the first lifted frame (21: 3 mm up), held
    EXPECT_TRUE(changed[f]);
    EXPECT_FLOAT_EQ(t(plan, f, 0), 0.1f) << f;
    EXPECT_FLOAT_EQ(t(plan, f, 2), 0.75f) << f;
  }
  for (int64_t f = 1; f < F; ++f)
    EXPECT_LT(std::hypot(t(plan, f, 0) - t(plan, f - 1, 0), t(plan, f, 1) - t(plan, f - 1, 1)), 0.0021)
        << "no jump at frame " << f;
  EXPECT_FLOAT_EQ(t(plan, 35, 2), t(before, 35, 2)) << "the lift's height is the plan's";
  EXPECT_NEAR(t(plan, 35, 0), t(before, 35, 0), 1e-6) << "the drift's offset has faded";
  for (int64_t f = 41; f < F; ++f) {  // landed at 40: stays, raised onto the top
    EXPECT_FLOAT_EQ(t(plan, f, 1), t(plan, 40, 1)) << f;
    EXPECT_NEAR(t(plan, f, 2), 0.75f, 1e-6) << f;
  }
  // Into features and back: an identity normaliser, the start's rows written as they are.
  diffusion::Rollout<float> r;
  r.batch = 1, r.frames = F;
  r.features.assign(F * repr::kFeatureDim, 0.f);
  const repr::Normalizer identity(std::vector<float>(repr::kFeatureDim, 0.f), std::vector<float>(repr::kFeatureDim, 1.f));
  dno::write_plan_object(r, plan, std::vector<uint8_t>(F, 1), identity, 1);
  for (int k = 0; k < 3; ++k) r.features[repr::kObjectTrans.begin + k] = t(plan, 0, k);
  r.features[repr::kObjectRot6d.begin] = r.features[repr::kObjectRot6d.begin + 4] = 1.f;
  const std::vector<float> tfm = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  const dno::ContactPlan back =
      dno::plan_from_features(nn::CView<float>(r.features.data(), {1, F, repr::kFeatureDim}),
                              nn::CView<float>(tfm.data(), {1, 4, 4}), identity);
  for (int64_t f = 0; f < F; ++f)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(back.object_trans[3 * f + k], t(plan, f, k), 1e-6) << f;
  // Never lifted nor touched: it rests throughout.
  dno::ContactPlan still = before;
  for (int64_t f = 20; f < 40; ++f) still.object_trans[3 * f + 2] = 0.75f;
  dno::ContactPlan slid = still;
  dno::rest_object(still, C, box, table);
  for (int64_t f = C; f < F; ++f) EXPECT_FLOAT_EQ(still.object_trans[3 * f + 1], 0.5f) << f;
  // Slid along the top with a contact on over frames [40, 55): the slide is kept, then it rests.
  for (int64_t f = 40; f < 55; ++f) slid.contacts[f * body::kAnchors + 7] = 1.f;
  dno::rest_object(slid, C, box, table);
  EXPECT_FLOAT_EQ(t(slid, 39, 1), 0.5f) << "at rest until the hand touches it";
  for (int64_t f = 40; f < 40 + dno::kGraspFrames; ++f) EXPECT_FLOAT_EQ(t(slid, f, 1), 0.5f) << "held still, " << f;
  for (int64_t f = 40 + dno::kGraspFrames + 10; f < 55; ++f)
    EXPECT_FLOAT_EQ(t(slid, f, 1), t(before, f, 1)) << "the slide, " << f;
  for (int64_t f = 56; f < F; ++f) EXPECT_FLOAT_EQ(t(slid, f, 1), t(slid, 55, 1)) << "released, " << f;
  // Still lifted (3 cm up) and held from frame 30 on, but the plan releases it from 50: it lands on
  // the top at 50 and stays there, though its contact labels were on.
  dno::ContactPlan held = before;
  for (int64_t f = 30; f < F; ++f) {
    held.object_trans[3 * f + 2] = 0.78f;
    held.contacts[f * body::kAnchors + 7] = 1.f;
  }
  dno::release_hands(held, 50);
  EXPECT_EQ(held.contacts[50 * body::kAnchors + 7], 0.f) << "no contact label where released";
  dno::rest_object(held, C, box, table);
  EXPECT_FLOAT_EQ(t(held, 49, 2), 0.78f) << "held up until the release";
  for (int64_t f = 50; f < F; ++f) {
    EXPECT_NEAR(t(held, f, 2), 0.75f, 1e-6) << "on the top, " << f;
    EXPECT_FLOAT_EQ(t(held, f, 1), t(before, 50, 1)) << f;
  }
}

// dno::carry_to_release: the plan's labels end at frame 29 with the box 10 cm up, and the plan brings
// it down 2 cm into the top and slides it 10 cm to the end spot by frame 45, untouched; the release is
// at 50. The hand keeps frame 29's grasp until the release, and the sunk frames are raised onto the
// top. A plan whose box stays where the labels end is left as it is.
TEST(Dno, TheHandCarriesTheObjectToWhereItIsLetGo) {
  const geometry::Mesh box = standing_box();
  const geometry::Table table = geometry::Table::canonical();
  const int64_t F = 60, C = 5, A = body::kAnchors, last = 29, from = 50;
  const auto path = [&](int64_t f) {
    float y = 0.5f, z = 0.75f;
    if (f >= 20 && f < 30) z += 0.1f;
    if (f >= 30 && f < 35) z += 0.1f - 0.12f * float(f - 29) / 5;        // down to 2 cm under the top by 34
    if (f >= 35) z -= 0.02f * float(std::max<int64_t>(0, 40 - f)) / 5;   // up onto it by 40
    if (f >= 35) y += 0.1f * float(std::min<int64_t>(f - 35, 10)) / 10;  // the slide
    return std::array<float, 3>{0.1f, y, z};
  };
  dno::ContactPlan plan = box_plan(F, 0.f, path);
  for (int64_t f = 20; f <= last; ++f) {
    plan.contacts[f * A + 7] = plan.contacts[f * A + 40] = 1.f;
    plan.local_points[(f * A + 7) * 3] = 0.03f;
  }
  const dno::ContactPlan before = plan;
  const std::vector<uint8_t> changed = dno::carry_to_release(plan, C, from, box, table);
  for (int64_t f = last + 1; f < from; ++f) {
    EXPECT_EQ(plan.contacts[f * A + 7], 1.f) << "held to the release, " << f;
    EXPECT_EQ(plan.contacts[f * A + 40], 1.f) << f;
    EXPECT_EQ(plan.local_points[(f * A + 7) * 3], 0.03f) << f;
    EXPECT_GE(plan.object_trans[3 * f + 2], 0.75f - 1e-6) << "not under the top, " << f;
    EXPECT_FLOAT_EQ(plan.object_trans[3 * f + 1], before.object_trans[3 * f + 1]) << "the plan's path, " << f;
    EXPECT_EQ(bool(changed[f]), before.object_trans[3 * f + 2] < 0.75f - 1e-6) << f;
  }
  for (int64_t f = from; f < F; ++f)
    EXPECT_EQ(plan.contacts[f * A + 7], 0.f) << "nothing after the release, " << f;
  EXPECT_FLOAT_EQ(plan.object_trans[3 * 32 + 2], before.object_trans[3 * 32 + 2])
      << "above the top: as planned";
  // The box stays where the labels end (set down at 29): no carry.
  dno::ContactPlan still = box_plan(F, 0.f, [](int64_t) { return std::array<float, 3>{0.1f, 0.5f, 0.75f}; });
  for (int64_t f = 20; f <= last; ++f) still.contacts[f * A + 7] = 1.f;
  const dno::ContactPlan unchanged = still;
  dno::carry_to_release(still, C, from, box, table);
  EXPECT_EQ(still.contacts, unchanged.contacts);
}

// dno::rest_between: the plan's box wanders 2 cm about its spot, 4 mm over the top, over frames
// [20, 40) that are to be a rest: there it keeps frame 20's pose dropped onto the top; the offset fades
// in over the 5 frames before and out over the 5 after, so the path has no jump; the rest of the
// path is the plan's.
TEST(Dno, AMoveThatGoesBackRestsMidWay) {
  const geometry::Mesh box = standing_box();
  const geometry::Table table = geometry::Table::canonical();
  const int64_t F = 60, C = 5;
  const auto path = [](int64_t f) {
    return std::array<float, 3>{0.1f + 0.02f * float(std::sin(0.3 * double(f))), 0.5f, 0.754f};
  };
  dno::ContactPlan plan = box_plan(F, 0.f, path);
  const dno::ContactPlan before = plan;
  const std::vector<uint8_t> changed = dno::rest_between(plan, C, {20, 40}, box, table);
  const auto t = [&](const dno::ContactPlan& p, int64_t f, int k) { return p.object_trans[3 * f + k]; };
  for (int64_t f = 20; f < 40; ++f) {
    EXPECT_FLOAT_EQ(t(plan, f, 0), t(before, 20, 0)) << "still, " << f;
    EXPECT_NEAR(t(plan, f, 2), 0.75f, 1e-6) << "on the top, " << f;
    EXPECT_TRUE(changed[f]);
  }
  for (int64_t f : {14, 45, 50}) {
    EXPECT_FALSE(changed[f]) << f;
    EXPECT_FLOAT_EQ(t(plan, f, 0), t(before, f, 0)) << "the plan's, " << f;
  }
  for (int64_t f = 15; f < 45; ++f) EXPECT_TRUE(changed[f]) << "the blends, " << f;
  for (int64_t f = 1; f < F; ++f)
    EXPECT_LT(std::abs(t(plan, f, 0) - t(plan, f - 1, 0)), 0.0075) << "no jump at frame " << f;
  EXPECT_EQ(dno::rest_between(plan, C, {3, 20}, box, table), std::vector<uint8_t>(F, 0)) << "into the start";
  EXPECT_EQ(dno::rest_between(plan, C, {50, 70}, box, table), std::vector<uint8_t>(F, 0)) << "past the end";
}

// dno::rest_object where the plan touches the object too early or lifts it before its first label:
// no hand is at the object in the first kReachFrames, and the lift that comes before the plan's
// first labelled frame gets that frame's grasp.
TEST(Dno, TheHandTakesTheObjectBeforeItMoves) {
  const geometry::Mesh box = standing_box();
  const geometry::Table table = geometry::Table::canonical();
  const int64_t F = 60, C = 5, lift = 25, label = 32;
  dno::ContactPlan plan = box_plan(F, 0.f, [&](int64_t f) {
    const float z = 0.75f + (f >= lift ? 0.01f * float(f - lift) : 0.f);
    return std::array<float, 3>{0.1f, 0.5f, z};
  });
  for (int64_t f = C; f < C + 4; ++f) plan.contacts[f * body::kAnchors + 3] = 1.f;  // at once: out of reach
  for (int64_t f = label; f < F; ++f) {
    plan.contacts[f * body::kAnchors + 7] = 1.f;
    plan.local_points[(f * body::kAnchors + 7) * 3] = 0.03f;
  }
  dno::rest_object(plan, C, box, table);
  for (int64_t f = C; f < C + dno::kReachFrames; ++f)
    EXPECT_EQ(plan.contacts[f * body::kAnchors + 3], 0.f) << "no touch in the first 0.5 s, " << f;
  const int64_t first = lift + 1;  // 1 cm up: off the top
  for (int64_t f = first; f < label; ++f) {
    EXPECT_EQ(plan.contacts[f * body::kAnchors + 7], 1.f) << "the first grasp carried back, " << f;
    EXPECT_EQ(plan.local_points[(f * body::kAnchors + 7) * 3], 0.03f) << f;
  }
  EXPECT_EQ(plan.contacts[(first - 1) * body::kAnchors + 7], 0.f);
  for (int64_t f = C; f < first + dno::kGraspFrames; ++f)
    EXPECT_FLOAT_EQ(plan.object_trans[3 * f + 2], 0.75f) << "at rest until held, " << f;
  EXPECT_GT(plan.object_trans[3 * (first + dno::kGraspFrames) + 2], 0.75f) << "then it moves";
  EXPECT_FLOAT_EQ(plan.object_trans[3 * 50 + 2], 0.75f + 0.01f * (50 - lift)) << "the plan's lift, after the blend";
}

// dno::grasp_unheld: a plan that lifts the box over frames [20, 40) without a label borrows the
// donor's frame with the most labels for every lifted frame; a plan with a label of its own, or a
// donor without one, changes nothing.
TEST(Dno, AnUnheldLiftBorrowsTheDonorsGrasp) {
  const geometry::Mesh box = standing_box();
  const geometry::Table table = geometry::Table::canonical();
  const dno::LossScene scene(builtin_body(), box, table, 1);
  const int64_t F = 60, C = 5, A = body::kAnchors;
  const auto lifted = [&](int64_t f) {
    return std::array<float, 3>{0.1f, 0.5f, 0.75f + (f >= 20 && f < 40 ? 0.05f : 0.f)};
  };
  const dno::ContactPlan unheld = box_plan(F, 0.f, lifted);
  dno::ContactPlan donor = box_plan(F, 0.f, lifted);
  for (int a : {31, 33, 40}) donor.contacts[50 * A + a] = 1.f;  // frame 50: three labels
  for (int a : {32, 35}) donor.contacts[45 * A + a] = 1.f;      // frame 45: two
  for (int k = 0; k < A * 3; ++k) donor.local_points[50 * A * 3 + k] = 0.001f * float(k);
  dno::ContactPlan plan = unheld;
  EXPECT_EQ(dno::grasp_unheld(plan, C, donor, scene), std::vector<uint8_t>{1});
  for (int64_t f = 0; f < F; ++f) {
    const bool up = f >= 20 && f < 40;
    for (int a = 0; a < A; ++a)
      EXPECT_EQ(plan.contacts[f * A + a], up ? donor.contacts[50 * A + a] : 0.f) << f << " " << a;
    if (up) {
      for (int k = 0; k < A * 3; ++k) EXPECT_EQ(plan.local_points[f * A * 3 + k], 0.001f * float(k)) << f;
    }
  }
  dno::ContactPlan held = unheld;
  held.contacts[30 * A + 7] = 1.f;
  EXPECT_EQ(dno::grasp_unheld(held, C, donor, scene), std::vector<uint8_t>{0});
  EXPECT_EQ(held.contacts, [&] { auto c = unheld.contacts; c[30 * A + 7] = 1.f; return c; }()) << "held: unchanged";
  dno::ContactPlan no_donor = unheld;
  EXPECT_EQ(dno::grasp_unheld(no_donor, C, unheld, scene), std::vector<uint8_t>{0});
  EXPECT_EQ(no_donor.contacts, unheld.contacts);
  EXPECT_THROW(dno::grasp_unheld(no_donor, C, box_plan(F - 1, 0.f, lifted), scene), Error);
}

// dno::settle_object: an object still 1.2 cm over the top and drifting when the plan releases it at
// frame 50 is set down at frame 50 - kSettleFrames and kept there; the offset fades in before.
TEST(Dno, TheObjectIsSetDownBeforeTheRelease) {
  const geometry::Mesh box = standing_box();
  const geometry::Table table = geometry::Table::canonical();
  const int64_t F = 60, C = 5, s = 50 - dno::kSettleFrames;
  dno::ContactPlan plan =
      box_plan(F, 1.f, [](int64_t f) { return std::array<float, 3>{0.1f + 0.001f * float(f), 0.5f, 0.762f}; });
  const dno::ContactPlan before = plan;
  const std::vector<uint8_t> changed = dno::settle_object(plan, C, 50, box, table);
  const auto t = [&](const dno::ContactPlan& p, int64_t f, int k) { return p.object_trans[3 * f + k]; };
  for (int64_t f = 0; f < s - 5; ++f) {
    EXPECT_FALSE(changed[f]) << f;
    EXPECT_FLOAT_EQ(t(plan, f, 2), 0.762f) << f;
  }
  for (int64_t f = s; f < F; ++f) {
    EXPECT_TRUE(changed[f]);
    EXPECT_NEAR(t(plan, f, 2), 0.75f, 1e-6) << "on the top, " << f;
    EXPECT_FLOAT_EQ(t(plan, f, 0), t(before, s, 0)) << "still, " << f;
  }
  for (int64_t f = s - 5; f < s; ++f) {
    EXPECT_LT(t(plan, f, 2), t(plan, f - 1, 2)) << "coming down, " << f;
    EXPECT_GT(t(plan, f, 2), 0.75f) << f;
  }
  // Too early to blend in after the start: nothing changes.
  dno::ContactPlan early = before;
  const std::vector<uint8_t> none = dno::settle_object(early, C, C + 8, box, table);
  EXPECT_EQ(*std::max_element(none.begin(), none.end()), 0);
}

// dno::add_second_hand on a box lifted over frames [20, 50) by three right-hand anchors at its
// corners (labels until frame 45): Both gives the left hand their mirror images through the plane
// normal to the person's right (x, then y), snapped to the box's corners; Pass hands it over at 35:
// the right hand alone before 35 - kPassOverlap, both to 35 + kPassOverlap, then the left alone
// while the box is off the top (the right's last grasp carried forward to 46..49), nothing after;
// named to start in the left hand, the roles swap; Named left moves the right's grasp to the left
// (its mirror image) and releases the right, Named right leaves the plan as it is.
TEST(Dno, TheSecondHandTakesTheMirrorGrasp) {
  const std::array<int32_t, body::kAnchors> m = dno::mirror_anchors(builtin_body());
  for (int i = 0; i < body::kAnchors; ++i) {
    EXPECT_EQ(m[size_t(m[size_t(i)])], i) << "an involution, " << i;
    EXPECT_NE(i < body::kAnchorsPerHand, m[size_t(i)] < body::kAnchorsPerHand) << "the other hand, " << i;
  }
  const geometry::Mesh box = standing_box();
  const dno::LossScene scene(builtin_body(), box, geometry::Table::canonical(), 1);
  const int64_t F = 60, C = 5, A = body::kAnchors;
  const int anchors[3] = {30, 35, 40};
  const float corners[3][3] = {{0.03f, 0.03f, 0.1f}, {0.03f, -0.03f, 0.1f}, {0.03f, 0.03f, 0.f}};
  dno::ContactPlan lifted = box_plan(F, 0.f, [](int64_t f) {
    return std::array<float, 3>{0.1f, 0.5f, 0.75f + (f >= 20 && f < 50 ? 0.05f : 0.f)};
  });
  for (int64_t f = 20; f < 46; ++f)
    for (int k = 0; k < 3; ++k) {
      lifted.contacts[f * A + anchors[k]] = 1.f;
      std::copy_n(corners[k], 3, &lifted.local_points[(f * A + anchors[k]) * 3]);
    }
  const auto labels = [&](const dno::ContactPlan& p, int64_t f, int hand) {
    return std::count_if(&p.contacts[f * A + hand * 30], &p.contacts[f * A + hand * 30 + 30], dno::label_on);
  };
  const auto mirrored = [&](const dno::ContactPlan& p, int64_t f, int k, int axis) {
    const float* q = &p.local_points[(f * A + m[size_t(anchors[k])]) * 3];
    for (int j = 0; j < 3; ++j) EXPECT_EQ(q[j], j == axis ? -corners[k][j] : corners[k][j]) << f << " " << k;
  };
  for (int axis : {0, 1}) {
    dno::ContactPlan both = lifted;
    dno::SecondHand how{dno::Hands::Both, {axis == 0 ? 1.f : 0.f, axis == 1 ? 1.f : 0.f, 0.f}, -1};
    EXPECT_EQ(dno::add_second_hand(both, C, how, scene), std::vector<uint8_t>{1});
    for (int64_t f = 0; f < F; ++f) {
      EXPECT_EQ(labels(both, f, 0), f >= 20 && f < 46 ? 3 : 0) << f;
      EXPECT_EQ(labels(both, f, 1), labels(lifted, f, 1)) << f;
      if (f >= 20 && f < 46)
        for (int k = 0; k < 3; ++k) mirrored(both, f, k, axis);
    }
  }
  // A pass from the plan's hand (named -1: the right) or from the named left hand (named 0): that
  // hand alone before the overlap, both over it, the other after; the left's points are the right's
  // mirrored, the right's its own.
  for (int named : {-1, 0}) {
    dno::ContactPlan pass = lifted;
    EXPECT_EQ(dno::add_second_hand(pass, C, {dno::Hands::Pass, {1.f, 0.f, 0.f}, 35, named}, scene),
              std::vector<uint8_t>{1});
    const int from = named < 0 ? 1 : named;
    for (int64_t f = 0; f < F; ++f) {
      const bool held = f >= 20 && f < 50;
      const bool before = held && f < 35 + dno::kPassOverlap, after = held && f >= 35 - dno::kPassOverlap;
      EXPECT_EQ(labels(pass, f, from), before ? 3 : 0) << named << " " << f;
      EXPECT_EQ(labels(pass, f, 1 - from), after ? 3 : 0) << named << " " << f;
      if (from == 0 ? before : after)
        for (int k = 0; k < 3; ++k) mirrored(pass, f, k, 0);
      if (from == 1 ? before : after) {
        for (int k = 0; k < 3; ++k) EXPECT_EQ(pass.local_points[(f * A + anchors[k]) * 3], corners[k][0]) << f;
      }
      // The first hand is released once the other holds alone; the plan's right hand where the named
      // left holds alone; the plan's own frames before the overlap, and both hands, nowhere.
      const uint8_t released = held && !before   ? losses::release_hand(from)
                               : named == 0 && held && !after ? losses::kReleaseRight
                                                              : 0;
      EXPECT_EQ(pass.release[size_t(f)], released) << named << " " << f;
    }
  }
  dno::ContactPlan left = lifted;
  EXPECT_EQ(dno::add_second_hand(left, C, {dno::Hands::Named, {1.f, 0.f, 0.f}, -1, 0}, scene), std::vector<uint8_t>{1});
  for (int64_t f = 0; f < F; ++f) {
    const bool held = f >= 20 && f < 46;
    EXPECT_EQ(labels(left, f, 0), held ? 3 : 0) << f;
    EXPECT_EQ(labels(left, f, 1), 0) << f;
    if (held)
      for (int k = 0; k < 3; ++k) mirrored(left, f, k, 0);
    EXPECT_EQ(left.release[size_t(f)], held ? losses::kReleaseRight : 0) << f;
  }
  dno::ContactPlan right = lifted;
  EXPECT_EQ(dno::add_second_hand(right, C, {dno::Hands::Named, {1.f, 0.f, 0.f}, -1, 1}, scene), std::vector<uint8_t>{0});
  EXPECT_EQ(right.contacts, lifted.contacts);
  EXPECT_TRUE(right.release.empty()) << "the named hand holds alone already";
  dno::ContactPlan none = box_plan(F, 0.f, [](int64_t) { return std::array<float, 3>{0.1f, 0.5f, 0.75f}; });
  EXPECT_EQ(dno::add_second_hand(none, C, {dno::Hands::Both, {1.f, 0.f, 0.f}, -1}, scene), std::vector<uint8_t>{0})
      << "no label: no grasp to lend";
  EXPECT_THROW(dno::add_second_hand(none, C, {dno::Hands::Pass, {1.f, 0.f, 0.f}, F}, scene), Error);
  EXPECT_THROW(dno::add_second_hand(none, C, {dno::Hands::Named, {1.f, 0.f, 0.f}, -1, -1}, scene), Error);
}

}  // namespace
}  // namespace hoidini::test
