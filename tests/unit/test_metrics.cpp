// The metrics of core/eval on constructed motions of the built-in body: a small box held 2 mm and
// 2 cm below the right palm (floating), pushed 3 mm into it (penetration), resting on the table
// (excluded), with contact distances, a goal, reference contacts, foot skate and jitter.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "body/builtin_body.h"
#include "body/rotations.h"
#include "body/skeleton.h"
#include "eval/metrics.h"
#include "geometry/scene.h"
#include "geometry/table.h"
#include "support/errors.h"
#include "support/meshes.h"
#include "support/assets.h"

namespace hoidini::test {
namespace {

using body::kAnchors;
using body::kJoints;

const body::BodyModel& builtin() {
  static const body::BodyModel& m = builtin_body();
  return m;
}

struct Motion {
  int64_t frames;
  std::vector<float> verts, joints, rot, trans, contacts, targets;
  explicit Motion(int64_t f)
      : frames(f),
        verts(static_cast<size_t>(f) * builtin().rest_vertices.size()),
        joints(static_cast<size_t>(f * kJoints * 3)),
        rot(static_cast<size_t>(f * 9)),
        trans(static_cast<size_t>(f * 3)),
        contacts(static_cast<size_t>(f * kAnchors)),
        targets(static_cast<size_t>(f * kAnchors * 3)) {
    for (int64_t i = 0; i < f; ++i) {
      std::copy(builtin().rest_vertices.begin(), builtin().rest_vertices.end(),
                verts.begin() + i * int64_t(builtin().rest_vertices.size()));
      std::copy(builtin().rest_joints.begin(), builtin().rest_joints.end(), joints.begin() + i * kJoints * 3);
      body::rotation_z(rot.data() + 9 * i, 0.3f);
    }
  }
  eval::MotionInput input(const geometry::Scene& object, const geometry::Table& table) const {
    eval::MotionInput in;
    in.body = &builtin();
    const int64_t nv = builtin().num_vertices();
    in.body_vertices = {verts.data(), {frames, nv, 3}};
    in.joints = {joints.data(), {frames, kJoints, 3}};
    in.object = &object;
    in.object_rot = {rot.data(), {frames, 3, 3}};
    in.object_trans = {trans.data(), {frames, 3}};
    in.table = &table;
    return in;
  }
};

// The lowest body vertex within 20 cm (in xy) of the right palm's centre. It is at most 15 cm from
// that centre, so every body vertex within 5 cm of it in xy is at least as high, and every other one
// is 4 cm or more from a 2 cm box centred under it.
std::array<double, 3> lowest_under_right_palm() {
  const body::BodyModel& m = builtin();
  std::array<double, 3> palm{0, 0, 0};
  for (int a = 30; a < 60; ++a)
    for (int c = 0; c < 3; ++c) palm[c] += m.rest_vertices[3 * m.anchors[a] + c] / 30.0;
  std::array<double, 3> best{0, 0, 1e9};
  for (int64_t v = 0; v < m.num_vertices(); ++v) {
    const float* p = m.rest_vertices.data() + 3 * v;
    if (std::hypot(p[0] - palm[0], p[1] - palm[1]) < 0.2 && p[2] < best[2]) best = {p[0], p[1], p[2]};
  }
  EXPECT_LT(std::hypot(best[0] - palm[0], best[1] - palm[1]), 0.15);
  return best;
}

TEST(Metrics, PenetrationFloatingRestingContactsAndGoal) {
  const geometry::Scene box(cube_mesh(0.01f));  // 2 cm cube
  const geometry::Table table = geometry::Table::canonical();
  const std::array<double, 3> v0 = lowest_under_right_palm();
  Motion m(4);
  // Frame 0: the box's top 2 mm under v0; 1: 3 mm above it (into the palm); 2: resting on the
  // table, away from the body; 3: 2 cm under v0.
  const double top[4] = {v0[2] - 0.002, v0[2] + 0.003, 0.75 + 0.02, v0[2] - 0.02};
  for (int f = 0; f < 4; ++f) {
    m.trans[3 * f] = float(f == 2 ? 0.0 : v0[0]);
    m.trans[3 * f + 1] = float(f == 2 ? 0.6 : v0[1]);
    m.trans[3 * f + 2] = float(top[f] - 0.01);
  }
  // Active anchors: 6 right-hand anchors 2 mm off at frame 0, one 4 mm off at frame 1.
  const auto anchor = [&](int f, int a) {
    return m.verts.data() + 3 * (f * builtin().num_vertices() + builtin().anchors[a]);
  };
  for (int a = 30; a < 36; ++a) {
    m.contacts[a] = 0.9f;
    for (int c = 0; c < 3; ++c) m.targets[3 * a + c] = anchor(0, a)[c] - (c == 2 ? 0.002f : 0.0f);
  }
  m.contacts[kAnchors + 40] = 0.41f;
  for (int c = 0; c < 3; ++c)
    m.targets[3 * (kAnchors + 40) + c] = anchor(1, 40)[c] + (c == 0 ? 0.004f : 0.0f);
  m.contacts[2 * kAnchors + 5] = 0.4f;  // not above 0.4 in float, as the reference compares: inactive
  // Goals at frame 0 (and 9, beyond the motion), 5 cm off, and at frame 3, exact.
  losses::GoalPose goal;
  goal.frames = {0, 9};
  goal.trans = {m.trans[0] + 0.03, m.trans[1] + 0.04, m.trans[2]};
  losses::GoalPose goal3;
  goal3.frames = {3};
  goal3.trans = {m.trans[9], m.trans[10], m.trans[11]};
  const std::vector<losses::GoalPose> goals = {goal, goal3};
  // Reference contacts: the right hand at frames 0 and 2, the left at frame 3.
  std::vector<float> ref(4 * kAnchors, 0.0f);
  ref[0 * kAnchors + 45] = ref[2 * kAnchors + 31] = ref[3 * kAnchors + 2] = 1.0f;

  eval::MotionInput in = m.input(box, table);
  in.contacts = {m.contacts.data(), {4, kAnchors}};
  in.targets = {m.targets.data(), {4, kAnchors, 3}};
  in.goals = &goals;
  in.reference_contacts = {ref.data(), {4, kAnchors}};
  const eval::Metrics r = eval::compute_metrics(in);

  ASSERT_EQ(r.frames.size(), 4u);
  EXPECT_FALSE(r.frames[0].resting);
  EXPECT_FALSE(r.frames[0].penetrating);
  EXPECT_NEAR(r.frames[0].distance_mm, 2.0, 1e-3);
  EXPECT_TRUE(r.frames[1].penetrating);
  EXPECT_NEAR(r.frames[1].depth_mm, 3.0, 1e-3);
  EXPECT_TRUE(r.frames[2].resting);
  EXPECT_NEAR(r.frames[3].distance_mm, 20.0, 1e-3);
  EXPECT_EQ(r.resting_frames, 1);
  EXPECT_EQ(r.penetration_frames, 1);
  EXPECT_NEAR(r.penetration_mm, 3.0, 1e-3);
  EXPECT_EQ(r.floating_frames, 2);
  EXPECT_NEAR(r.floating_mm, 11.0, 1e-3);
  EXPECT_EQ(r.active_anchors, 7);
  EXPECT_NEAR(r.contact_distance_mm, (6 * 2.0 + 4.0) / 7, 1e-3);
  // The same anchors' unsigned distance to the cube's surface, from the cube's own geometry.
  const auto to_cube = [&](int f, const float* p) {
    const float* rot = m.rot.data() + 9 * f;
    const float* t = m.trans.data() + 3 * f;
    double outside = 0, inside = -1e9;
    for (int i = 0; i < 3; ++i) {  // R^T (p - t), minus the half size
      const double e =
          std::abs(rot[i] * (p[0] - t[0]) + rot[3 + i] * (p[1] - t[1]) + rot[6 + i] * (p[2] - t[2])) - 0.01;
      outside += e > 0 ? e * e : 0;
      inside = std::max(inside, e);
    }
    return outside > 0 ? std::sqrt(outside) : -inside;
  };
  double surface = to_cube(1, anchor(1, 40));
  for (int a = 30; a < 36; ++a) surface += to_cube(0, anchor(0, a));
  ASSERT_GT(surface, 0.001);
  EXPECT_NEAR(r.anchor_surface_mm, 1000 * surface / 7, 2e-3);
  EXPECT_EQ(r.goal_frames, 2);
  EXPECT_NEAR(r.goal_error_cm, 2.5, 1e-4);
  // Hand contact (within 5 mm or inside): right hand at frames 0 and 1.
  EXPECT_TRUE(r.has_reference);
  EXPECT_EQ(r.contact_tp, 1);
  EXPECT_EQ(r.contact_fp, 1);
  EXPECT_EQ(r.contact_fn, 2);
  EXPECT_NEAR(r.contact_precision, 0.5, 1e-12);
  EXPECT_NEAR(r.contact_recall, 1.0 / 3, 1e-12);
  EXPECT_NEAR(r.contact_f1, 0.4, 1e-12);
  // A still body: no skate, no jitter.
  EXPECT_EQ(r.foot_skate_cm, 0.0);
  EXPECT_NEAR(r.jitter, 0.0, 1e-9);
}

// The box resting on the table is excluded whatever the body does; lifted 1 cm it counts again.
TEST(Metrics, AtTableHeightMeansWithinFiveMillimetresOfTheTop) {
  const geometry::Scene box(cube_mesh(0.01f));
  const geometry::Table table = geometry::Table::canonical();
  Motion m(3);
  const double bottom[3] = {0.75 + 0.004, 0.75 - 0.01, 0.75 + 0.01};  // resting, sunk, lifted
  for (int f = 0; f < 3; ++f) {
    m.trans[3 * f + 1] = 0.6f;
    m.trans[3 * f + 2] = float(bottom[f] + 0.01);
  }
  const eval::Metrics r = eval::compute_metrics(m.input(box, table));
  EXPECT_TRUE(r.frames[0].resting);
  EXPECT_TRUE(r.frames[1].resting);
  EXPECT_FALSE(r.frames[2].resting);
  EXPECT_EQ(r.floating_frames, 1);
  EXPECT_GT(r.floating_mm, 100.0);  // far from the body
  EXPECT_FALSE(r.has_reference);
  EXPECT_EQ(r.active_anchors, 0);
}

TEST(Metrics, FootSkateAndJitter) {
  const geometry::Scene box(cube_mesh(0.01f));
  const geometry::Table table = geometry::Table::canonical();
  const int64_t frames = 10;
  Motion m(frames);
  for (int64_t f = 0; f < frames; ++f) {
    m.trans[3 * f + 2] = 3.0f;  // the box far above
    float* j = m.joints.data() + f * kJoints * 3;
    for (int k = 0; k < kJoints * 3; ++k) j[k] = 0.5f;  // everything 0.5 m up, still
    j[3 * body::kLeftFoot + 2] = 0.0f;                  // the floor; sliding 1 cm per frame
    j[3 * body::kLeftFoot] = 0.01f * float(f);
    j[3 * body::kRightFoot + 2] = 0.02f;  // h / H = 1/2; sliding 1 cm per frame
    j[3 * body::kRightFoot + 1] = 0.01f * float(f);
    j[3 * 7 + 2] = 0.09f;  // left ankle above its 8 cm, sliding: no skate
    j[3 * 7] = 0.05f * float(f);
  }
  eval::Metrics r = eval::compute_metrics(m.input(box, table));
  const double left = 0.01 * 9 / frames, right = 0.01 * 9 * (2 - std::sqrt(2.0)) / frames;
  EXPECT_NEAR(r.foot_skate_cm, 100 * (left + right) / 4, 1e-5);
  EXPECT_NEAR(r.jitter, 0.0, 1e-4);  // constant velocities (float rounding times fps^3)
  // One joint on x = a t^3: jerk 6a, the mean over the 52 joints.
  for (int64_t f = 0; f < frames; ++f)
    m.joints[(f * kJoints + 30) * 3] += float(0.5 * std::pow(double(f) / 20.0, 3));
  r = eval::compute_metrics(m.input(box, table));
  EXPECT_NEAR(r.jitter, 6 * 0.5 / kJoints, 1e-3);
}

// The cost of the metrics of 100 frames, the box under the right palm (a body BVH every frame).
TEST(Metrics, Timing100Frames) {
  const geometry::Scene box(cube_mesh(0.01f));
  const geometry::Table table = geometry::Table::canonical();
  const std::array<double, 3> v0 = lowest_under_right_palm();
  Motion m(100);
  for (int f = 0; f < 100; ++f) {
    m.trans[3 * f] = float(v0[0]);
    m.trans[3 * f + 1] = float(v0[1]);
    m.trans[3 * f + 2] = float(v0[2] - 0.02 + 0.0002 * f);  // the top from 1 cm below v0 to 1 cm above
  }
  const auto t0 = std::chrono::steady_clock::now();
  const eval::Metrics r = eval::compute_metrics(m.input(box, table));
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GT(r.penetration_frames, 0);
  EXPECT_GT(r.floating_frames, 0);
  std::printf("metrics of 100 frames of the built-in body: %.1f ms (%d threads)\n", ms,
              omp_get_max_threads());
}

TEST(Metrics, ChecksItsInputs) {
  const geometry::Scene box(cube_mesh(0.01f));
  const geometry::Table table = geometry::Table::canonical();
  Motion m(2);
  eval::MotionInput in = m.input(box, table);
  in.joints = {m.joints.data(), {2, 51, 3}};
  EXPECT_TRUE(contains(error_of([&] { eval::compute_metrics(in); }), "joints"));
  in = m.input(box, table);
  in.table = nullptr;
  EXPECT_TRUE(contains(error_of([&] { eval::compute_metrics(in); }), "required"));
}

}  // namespace
}  // namespace hoidini::test
