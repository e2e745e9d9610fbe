// Analytic cases of every DNO loss term (core/losses) on hand-made geometry and on the built-in body
// with library objects, plus the timing of the phase-2 terms for 100 frames of the built-in body.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <string>
#include <vector>

#include "body/builtin_body.h"
#include "body/face.h"
#include "body/rotations.h"
#include "body/skeleton.h"
#include "geometry/decimate.h"
#include "geometry/mesh.h"
#include "geometry/mesh_io.h"
#include "geometry/scene.h"
#include "geometry/table.h"
#include "losses/body_object.h"
#include "losses/body_vertices.h"
#include "losses/contact.h"
#include "losses/motion_losses.h"
#include "losses/object_losses.h"
#include "losses/penetration.h"
#include "losses/scene_losses.h"
#include "nn/rng.h"
#include "support/assets.h"
#include "support/errors.h"
#include "support/loss_fixture.h"
#include "support/meshes.h"

namespace hoidini::test {
namespace {

using namespace hoidini::losses;
using body::kAnchors;
using body::kJoints;
using nn::Shape;

template <class T = double>
struct Buf {
  std::vector<T> data;
  Shape shape;
  explicit Buf(Shape s, T fill = T(0)) : data(static_cast<size_t>(s.numel()), fill), shape(s) {}
  View<T> view() { return {data.data(), shape}; }
  CView<T> cview() const { return {data.data(), shape}; }
};

const body::BodyModel& builtin() {
  static const body::BodyModel& m = builtin_body();
  return m;
}
const BodyLossVertices& builtin_layout() {
  static const BodyLossVertices l = body_loss_vertices(builtin());
  return l;
}
// The built-in body's rest pose (T-pose) as subset vertices [1, F, n, 3], shifted by `shift` per frame.
Buf<> rest_subset(int64_t frames, const std::array<double, 3>& shift = {0, 0, 0}) {
  const BodyLossVertices& l = builtin_layout();
  Buf<> v({1, frames, l.size(), 3});
  for (int64_t f = 0; f < frames; ++f)
    for (int64_t r = 0; r < l.size(); ++r)
      for (int c = 0; c < 3; ++c)
        v.data[(f * l.size() + r) * 3 + c] = builtin().rest_vertices[3 * l.ids[r] + c] + double(f) * shift[c];
  return v;
}

void rot_z(double* r, double a) {
  body::rotation_z(r, a);
}

// ---- layout ----

TEST(Losses, BodyLossVerticesOfTheBuiltinBody) {
  const body::BodyModel& m = builtin();
  const BodyLossVertices& l = builtin_layout();
  EXPECT_TRUE(std::is_sorted(l.ids.begin(), l.ids.end()));
  EXPECT_EQ(std::adjacent_find(l.ids.begin(), l.ids.end()), l.ids.end());
  for (int a = 0; a < kAnchors; ++a) EXPECT_EQ(l.ids[l.anchors[a]], m.anchors[a]);
  for (int h = 0; h < 2; ++h) {
    ASSERT_EQ(l.hands[h].vertices.size(), m.hands[h].vertices.size());
    for (size_t i = 0; i < m.hands[h].vertices.size(); ++i)
      EXPECT_EQ(l.ids[l.hands[h].vertices[i]], m.hands[h].vertices[i]);
    for (size_t i = 0; i < m.hands[h].rim.size(); ++i) EXPECT_EQ(l.ids[l.hands[h].rim[i]], m.hands[h].rim[i]);
    EXPECT_EQ(l.hands[h].num_points(), int64_t(m.hands[h].vertices.size()) + 1);
  }
  // Each arm vertex once (spec 16.9: the reference counts rightHand twice).
  size_t arm_total = 0;
  for (body::Part p : {body::Part::LeftHand, body::Part::RightHand, body::Part::LeftForeArm,
                       body::Part::RightForeArm, body::Part::LeftArm, body::Part::RightArm})
    arm_total += m.parts.at(p).size();
  std::vector<int32_t> arms = l.arms;
  std::sort(arms.begin(), arms.end());
  EXPECT_EQ(std::adjacent_find(arms.begin(), arms.end()), arms.end());
  EXPECT_EQ(arms.size(), arm_total);  // the built-in parts are disjoint
  EXPECT_EQ(l.torso.size(), m.parts.at(body::Part::Hips).size() + m.parts.at(body::Part::Spine).size() +
                                m.parts.at(body::Part::Spine1).size() +
                                m.parts.at(body::Part::Spine2).size());
  EXPECT_LT(l.size(), m.num_vertices());
}

// ---- penetration ----

// A 2 mm cube "hand" (its cap at the centre) 1 cm inside the +x face of a 10 cm box object.
TEST(Losses, PenetrationOfACubeAtAKnownDepthInABox) {
  const std::vector<int32_t> all = {0, 1, 2, 3, 4, 5, 6, 7};
  std::array<HandSpec, 2> hands{HandSpec{cube_mesh(0.001f), all}, HandSpec{cube_mesh(0.001f), all}};
  const BodyLossVertices layout = synthetic_layout(16, hands, {0, 8});
  const HandPenetration pen(layout, box_mesh({0.05f, 0.05f, 0.05f}));
  double r[9];
  rot_z(r, 0.4);
  const std::array<double, 3> t{0.2, 0.1, 0.9};
  const auto world = [&](std::array<double, 3> p) {
    return std::array<double, 3>{r[0] * p[0] + r[1] * p[1] + r[2] * p[2] + t[0],
                                 r[3] * p[0] + r[4] * p[1] + r[5] * p[2] + t[1],
                                 r[6] * p[0] + r[7] * p[1] + r[8] * p[2] + t[2]};
  };
  // Frame 0: left cube at object-local (0.04, 0, 0); frame 1: outside. The right cube is outside.
  Buf<> v({1, 2, 16, 3}), rot({1, 2, 3, 3}), trans({1, 2, 3});
  for (int f = 0; f < 2; ++f) {
    std::vector<double> fv(16 * 3);
    place_mesh(fv, cube_mesh(0.001f), 0, r, world({f == 0 ? 0.04 : 0.08, 0, 0}));
    place_mesh(fv, cube_mesh(0.001f), 8, r, world({0, 0.2, 0}));
    std::copy(fv.begin(), fv.end(), v.data.begin() + f * 48);
    std::copy(r, r + 9, rot.data.begin() + 9 * f);
    std::copy(t.begin(), t.end(), trans.data.begin() + 3 * f);
  }
  const PenetrationSelection sel = pen.select<double>(v.cview(), rot.cview(), trans.cview());
  ASSERT_EQ(sel.hits.size(), 9u);  // the 8 corners and the cap, all left-in-object
  for (const PenetrationHit& h : sel.hits) {
    EXPECT_EQ(h.pair, PenetrationPair::LeftInObject);
    EXPECT_EQ(h.frame, 0);
  }
  // The mean over the 9 inside points of sqrt(depth^2 + 1e-8), over F = 2 frames.
  const auto dist = [](double x) { return std::sqrt(x * x + 1e-8); };
  const double per_frame = (4 * dist(0.011) + 4 * dist(0.009) + dist(0.01)) / 9;
  Buf<> loss({1}), d({1, 2, 16, 3});
  pen.evaluate<double>(loss.view(), d.view(), v.cview(), rot.cview(), trans.cview(), sel, 1.0);
  EXPECT_NEAR(loss.data[0], per_frame / 2, 1e-8);  // float barycentrics
  // The gradients of the 9 points, (p - q) / d / 9 / F each, all along the local -x (away from the face).
  const double expect_sum = -(4 * 0.011 / dist(0.011) + 4 * 0.009 / dist(0.009) + 0.01 / dist(0.01)) / 9 / 2;
  std::array<double, 3> sum{0, 0, 0};
  for (int i = 0; i < 16; ++i)
    for (int c = 0; c < 3; ++c) sum[c] += d.data[3 * i + c];
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(sum[c], expect_sum * r[3 * c], 1e-6) << c;  // float barycentrics
  for (size_t i = 48; i < d.data.size(); ++i) EXPECT_EQ(d.data[i], 0.0);
  // Float gives the same.
  Buf<float> vf({1, 2, 16, 3}), rf({1, 2, 3, 3}), tf({1, 2, 3}), lf({1});
  std::copy(v.data.begin(), v.data.end(), vf.data.begin());
  std::copy(rot.data.begin(), rot.data.end(), rf.data.begin());
  std::copy(trans.data.begin(), trans.data.end(), tf.data.begin());
  pen(lf.view(), View<float>{}, vf.cview(), rf.cview(), tf.cview(), 1.0f);
  EXPECT_NEAR(lf.data[0], per_frame / 2, 1e-7);
}

// Two cube "hands" (half sizes, centres) and a box object at `object_at`, unrotated, one frame.
struct CubeScene {
  CubeScene(float left_half, std::array<double, 3> left_at, float right_half, std::array<double, 3> right_at,
            float object_half, std::array<double, 3> object_at)
      : layout(synthetic_layout(16, {HandSpec{cube_mesh(left_half), kAll}, HandSpec{cube_mesh(right_half), kAll}},
                                {0, 8})),
        pen(layout, box_mesh({object_half, object_half, object_half})),
        v({1, 1, 16, 3}),
        rot({1, 1, 3, 3}),
        trans({1, 1, 3}) {
    const double id[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    std::vector<double> fv(48);
    place_mesh(fv, cube_mesh(left_half), 0, id, left_at);
    place_mesh(fv, cube_mesh(right_half), 8, id, right_at);
    std::copy(fv.begin(), fv.end(), v.data.begin());
    std::copy(id, id + 9, rot.data.begin());
    std::copy(object_at.begin(), object_at.end(), trans.data.begin());
  }
  inline static const std::vector<int32_t> kAll = {0, 1, 2, 3, 4, 5, 6, 7};
  BodyLossVertices layout;
  HandPenetration pen;
  Buf<> v, rot, trans;
};

// Hand in hand: a 2 cm cube whose +x face is 4 mm inside a 4 cm cube; the big cube's points are
// outside the small one, so only left -> right counts. The object is at the origin, far away.
TEST(Losses, PenetrationBetweenHands) {
  CubeScene s(0.01f, {1.0, 0, 0}, 0.02f, {1.026, 0, 0}, 0.05f, {0, 0, 0});
  const PenetrationSelection sel = s.pen.select<double>(s.v.cview(), s.rot.cview(), s.trans.cview());
  ASSERT_EQ(sel.hits.size(), 4u);
  for (const PenetrationHit& h : sel.hits) EXPECT_EQ(h.pair, PenetrationPair::LeftInRight);
  Buf<> loss({1}), d({1, 1, 16, 3});
  s.pen.evaluate<double>(loss.view(), d.view(), s.v.cview(), s.rot.cview(), s.trans.cview(), sel, 1.0);
  const double dist = std::sqrt(0.004 * 0.004 + 1e-8);
  EXPECT_NEAR(loss.data[0], dist, 1e-9);  // the mean over the 4 inside points
  // Both hands get gradient, equal and opposite in total (the distance depends on their difference).
  double left = 0, right = 0;
  for (int i = 0; i < 8; ++i) left += d.data[3 * i], right += d.data[3 * (8 + i)];
  EXPECT_NEAR(left, 0.004 / dist, 1e-6);  // descending moves the small cube's face back out, to -x
  EXPECT_NEAR(left + right, 0, 1e-8);
}

// The object inside a hand: a 1 cm cube object whose +x face is 3 mm inside the 2 cm cube left hand
// (x in [0.49, 0.51]), the right hand far away; only object -> left counts, and the gradient goes to
// the hand alone.
TEST(Losses, PenetrationOfTheObjectInAHand) {
  CubeScene s(0.01f, {0.5, 0, 0}, 0.01f, {-0.5, 0, 0}, 0.005f, {0.49 + 0.003 - 0.005, 0, 0});
  const PenetrationSelection sel = s.pen.select<double>(s.v.cview(), s.rot.cview(), s.trans.cview());
  ASSERT_EQ(sel.hits.size(), 4u);  // the object's four +x corners
  for (const PenetrationHit& h : sel.hits) EXPECT_EQ(h.pair, PenetrationPair::ObjectInLeft);
  Buf<> loss({1}), d({1, 1, 16, 3});
  s.pen.evaluate<double>(loss.view(), d.view(), s.v.cview(), s.rot.cview(), s.trans.cview(), sel, 1.0);
  const double dist = std::sqrt(0.003 * 0.003 + 1e-8);
  EXPECT_NEAR(loss.data[0], dist, 1e-6);  // float barycentrics
  // The hand's total gradient is along -x: descending moves it to +x, its -x face off the object.
  double left[3] = {0, 0, 0};
  for (int i = 0; i < 8; ++i)
    for (int c = 0; c < 3; ++c) left[c] += d.data[3 * i + c];
  EXPECT_NEAR(left[0], -0.003 / dist, 1e-5);
  EXPECT_NEAR(left[1], 0, 1e-9);
  EXPECT_NEAR(left[2], 0, 1e-9);
  for (size_t i = 24; i < d.data.size(); ++i) EXPECT_EQ(d.data[i], 0.0);
}

// The right palm of the built-in body pushed 3 mm into a box: the value matches the brute-force mean
// over the hand's points inside the box of their depth.
TEST(Losses, PenetrationOfTheBuiltinHandInABox) {
  const BodyLossVertices& l = builtin_layout();
  Buf<> v = rest_subset(1);
  const HandRows& hand = l.hands[1];
  std::vector<std::array<double, 3>> pts;
  for (int32_t r : hand.vertices) pts.push_back({v.data[3 * r], v.data[3 * r + 1], v.data[3 * r + 2]});
  std::array<double, 3> cap{0, 0, 0};
  for (int32_t r : hand.rim)
    for (int c = 0; c < 3; ++c) cap[c] += v.data[3 * r + c] / double(hand.rim.size());
  pts.push_back(cap);
  const auto lowest = *std::min_element(pts.begin(), pts.end(), [](auto& a, auto& b) { return a[2] < b[2]; });
  const std::array<float, 3> h{0.03f, 0.03f, 0.03f};
  const std::array<double, 3> centre{lowest[0], lowest[1], lowest[2] + 0.003 - 0.03};
  const HandPenetration pen(l, box_mesh(h));
  Buf<> rot({1, 1, 3, 3}), trans({1, 1, 3});
  rot_z(rot.data.data(), 0.0);
  std::copy(centre.begin(), centre.end(), trans.data.begin());
  double expect = 0;
  int inside = 0;
  for (const auto& p : pts) {
    double depth = 1e9;
    for (int c = 0; c < 3; ++c) depth = std::min(depth, double(h[c]) - std::abs(p[c] - centre[c]));
    if (depth <= 0) continue;
    ++inside;
    expect += std::sqrt(depth * depth + 1e-8);
  }
  expect /= double(inside);
  ASSERT_GT(inside, 3);
  const PenetrationSelection sel = pen.select<double>(v.cview(), rot.cview(), trans.cview());
  for (const PenetrationHit& hit : sel.hits) ASSERT_EQ(hit.pair, PenetrationPair::RightInObject);  // no box corner in the hand
  Buf<> loss({1}), d({1, 1, l.size(), 3});
  pen(loss.view(), d.view(), v.cview(), rot.cview(), trans.cview(), 1.0);
  EXPECT_NEAR(loss.data[0], expect, 1e-3 * expect);
  EXPECT_LE(loss.data[0], std::sqrt(0.003 * 0.003 + 1e-8) + 1e-9);
  // The box 1 cm lower: nothing inside.
  trans.data[2] -= 0.01;
  pen(loss.view(), View<double>{}, v.cview(), rot.cview(), trans.cview(), 1.0);
  EXPECT_EQ(loss.data[0], 0.0);
}

// The grid's shortcut answers as the ray cast does, on points all over the mug's bounding box.
TEST(Losses, PenetrationGridAgreesWithTheRayCast) {
  const geometry::Mesh mug = geometry::load_mesh(std::string(HOIDINI_ASSETS_DIR) + "/mug.ply").mesh;
  const HandPenetration pen(builtin_layout(), mug);
  const geometry::Bounds b = geometry::bounds(mug);
  nn::Rng rng(3);
  int inside = 0;
  for (int i = 0; i < 20000; ++i) {
    geometry::Vec3f p;
    for (int c = 0; c < 3; ++c) p[c] = float(rng.uniform(b.lo[c] - 0.002, b.hi[c] + 0.002));
    const bool ray = pen.object().inside(p);
    inside += ray;
    ASSERT_EQ(pen.inside_object(p), ray) << p[0] << " " << p[1] << " " << p[2];
  }
  EXPECT_GT(inside, 1000);
}

TEST(Losses, PenetrationChecksShapes) {
  const BodyLossVertices& l = builtin_layout();
  const HandPenetration pen(l, box_mesh({0.03f, 0.03f, 0.03f}));
  Buf<> v({1, 2, 7, 3}), rot({1, 2, 3, 3}), trans({1, 2, 3});
  EXPECT_TRUE(
      contains(error_of([&] { pen.select<double>(v.cview(), rot.cview(), trans.cview()); }), "loss subset"));
}

// ---- contact ----

TEST(Losses, ContactIsZeroOnTargetsAndL4MeanOffThem) {
  const BodyLossVertices& l = builtin_layout();
  const int64_t frames = 3;
  Buf<> v = rest_subset(frames), targets({1, frames, kAnchors, 3}), contacts({1, frames, kAnchors}, 0.9);
  for (int64_t f = 0; f < frames; ++f)
    for (int a = 0; a < kAnchors; ++a)
      for (int c = 0; c < 3; ++c)
        targets.data[(f * kAnchors + a) * 3 + c] = v.data[(f * l.size() + l.anchors[a]) * 3 + c];
  Buf<> loss({1}), d({1, frames, l.size(), 3});
  contact_loss<double>(loss.view(), d.view(), v.cview(), l, targets.cview(), contacts.cview(), 1.0);
  EXPECT_EQ(loss.data[0], 0.0);
  for (double x : d.data) EXPECT_EQ(x, 0.0);
  // One right-hand anchor 1 cm off in x at frame 1; inactive anchors far off do not count.
  targets.data[(1 * kAnchors + 40) * 3] += 0.01;
  for (int a : {3, 50}) {
    contacts.data[2 * kAnchors + a] = 0.4;  // not above the threshold
    targets.data[(2 * kAnchors + a) * 3 + 1] += 0.5;
  }
  contact_loss<double>(loss.view(), d.view(), v.cview(), l, targets.cview(), contacts.cview(), 1.0);
  EXPECT_NEAR(loss.data[0], 0.01 / std::pow(double(frames) * 30 * 3, 0.25), 1e-12);
  // Both hands off: the per-hand values add.
  targets.data[(0 * kAnchors + 7) * 3 + 2] -= 0.02;
  contact_loss<double>(loss.view(), {}, v.cview(), l, targets.cview(), contacts.cview(), 1.0);
  EXPECT_NEAR(loss.data[0], 0.03 / std::pow(double(frames) * 30 * 3, 0.25), 1e-12);
}

TEST(Losses, ContactTargetsSnapToTheTemplateAndArePosed) {
  const geometry::Mesh box = box_mesh({0.05f, 0.03f, 0.02f});
  Buf<> local({1, 1, kAnchors, 3}), rot({1, 1, 3, 3}), trans({1, 1, 3}), targets({1, 1, kAnchors, 3});
  for (int a = 0; a < kAnchors; ++a) {
    const float* p = box.vertex(a % 8);
    for (int c = 0; c < 3; ++c) local.data[3 * a + c] = 0.8 * p[c];  // nearer vertex a % 8 than any other
  }
  rot_z(rot.data.data(), 0.7);
  trans.data = {0.3, -0.2, 0.8};
  contact_targets<double>(targets.view(), local.cview(), rot.cview(), trans.cview(), box.vertex_view());
  for (int a = 0; a < kAnchors; ++a) {
    const float* p = box.vertex(a % 8);
    for (int c = 0; c < 3; ++c) {
      const double* r = rot.data.data() + 3 * c;
      EXPECT_NEAR(targets.data[3 * a + c], r[0] * p[0] + r[1] * p[1] + r[2] * p[2] + trans.data[c], 1e-7);
    }
  }
}

// ---- object vs table ----

TEST(Losses, ObjectAboveTable) {
  const geometry::Table table = geometry::Table::canonical();
  Buf<> pts({1, 3, 8, 3});  // a 10 cm cube's corners: 4 at the bottom, 4 at the top
  const auto place = [&](int f, double bottom, double x) {
    for (int i = 0; i < 8; ++i) {
      pts.data[(f * 8 + i) * 3] = x + ((i & 1) ? 0.05 : -0.05);
      pts.data[(f * 8 + i) * 3 + 1] = 0.65 + ((i & 2) ? 0.05 : -0.05);
      pts.data[(f * 8 + i) * 3 + 2] = bottom + ((i & 4) ? 0.1 : 0.0);
    }
  };
  Buf<> loss({1}), d({1, 3, 8, 3});
  // Resting on the top, and at start frame 0: 0.
  for (int f = 0; f < 3; ++f) place(f, 0.75, 0.0);
  object_above_table<double>(loss.view(), d.view(), pts.cview(), table, 0, 1.0);
  EXPECT_EQ(loss.data[0], 0.0);
  // Frame 2 sunk 1 cm: its 4 bottom corners give pen + e^pen - 1, pen = 0.01.
  place(2, 0.74, 0.0);
  const double h = 0.01 + std::exp(0.01) - 1;
  object_above_table<double>(loss.view(), d.view(), pts.cview(), table, 0, 1.0);
  EXPECT_NEAR(loss.data[0], 4 * h / 24, 1e-12);
  EXPECT_NEAR(d.data[(2 * 8 + 0) * 3 + 2], -(1 + std::exp(0.01)) / 24, 1e-12);
  // From start frame 2 the mean is over that frame only; beside the table nothing counts.
  object_above_table<double>(loss.view(), {}, pts.cview(), table, 2, 1.0);
  EXPECT_NEAR(loss.data[0], 4 * h / 8, 1e-12);
  place(2, 0.74, 0.7);
  object_above_table<double>(loss.view(), {}, pts.cview(), table, 2, 1.0);
  EXPECT_EQ(loss.data[0], 0.0);
  object_above_table<double>(loss.view(), {}, pts.cview(), table, 5, 1.0);
  EXPECT_EQ(loss.data[0], 0.0);
}

// ---- body vs table ----

TEST(Losses, ArmsAboveTableAndTorsoOffTheEdge) {
  const geometry::Table table = geometry::Table::canonical();  // near edge y = 0.35, top 0.75
  const BodyLossVertices& l = builtin_layout();
  Buf<> v({1, 2, l.size(), 3});
  for (int64_t i = 0; i < 2 * l.size(); ++i) v.data[3 * i + 2] = 2.0;  // every vertex high above
  const auto set = [&](int f, int32_t row, double x, double y, double z) {
    double* p = v.data.data() + (f * l.size() + row) * 3;
    p[0] = x, p[1] = y, p[2] = z;
  };
  Buf<> loss({1});
  body_above_table<double>(loss.view(), {}, v.cview(), l, table, 1.0);
  EXPECT_EQ(loss.data[0], 0.0);
  set(1, l.arms[10], 0.1, 0.6, 0.74);  // 1 cm into the top
  set(0, l.arms[20], 0.1, 0.2, 0.70);  // below the top's height but off the footprint
  set(0, l.torso[5], 0.0, 0.6, 0.70);  // torso vertices do not count here
  Buf<> d({1, 2, l.size(), 3});
  body_above_table<double>(loss.view(), d.view(), v.cview(), l, table, 1.0);
  EXPECT_NEAR(loss.data[0], 0.01 / (2.0 * double(l.arms.size())), 1e-12);
  EXPECT_NEAR(d.data[(l.size() + l.arms[10]) * 3 + 2], -1.0 / (2.0 * double(l.arms.size())), 1e-12);

  torso_side_table<double>(loss.view(), {}, v.cview(), l, table, 1.0);
  EXPECT_EQ(loss.data[0], 0.0);
  set(0, l.torso[5], 0.0, 0.355, 0.76);  // 1 cm above the top, 5 mm past the near edge
  set(1, l.torso[6], 0.0, 0.375, 0.76);  // 2.5 cm past it: clear of the 2 cm margin
  set(1, l.torso[7], 0.0, 0.355, 0.78);  // 3 cm above: outside the 2 cm band
  set(1, l.torso[8], 0.0, 0.345, 0.76);  // in front of the edge: outside the footprint
  torso_side_table<double>(loss.view(), d.view(), v.cview(), l, table, 1.0);
  EXPECT_NEAR(loss.data[0], 0.015 * 0.015 / (2.0 * double(l.torso.size())), 1e-12);
}

// ---- goal and static ----

TEST(Losses, GoalPose) {
  const int64_t frames = 6;
  Buf<> rot({2, frames, 3, 3}), trans({2, frames, 3});
  for (int64_t i = 0; i < 2 * frames; ++i) rot_z(rot.data.data() + 9 * i, 0.0);
  GoalPose goal;
  goal.frames = {1, 3, 4, 9};
  goal.trans = {0, 0, 0, 0, 0, 0};
  goal.rot = std::vector<double>(rot.data.begin(), rot.data.begin() + 9);
  goal.rot.insert(goal.rot.end(), rot.data.begin(), rot.data.begin() + 9);
  // On target the angle is the clamp's floor arccos(1 - 1e-6) ~ 1.4e-3 rad, as in the reference.
  const double floor = std::acos(1 - kGeodesicEps);
  Buf<> loss({2});
  goal_loss<double>(loss.view(), {}, {}, rot.cview(), trans.cview(), goal, 0, 1.0);
  EXPECT_NEAR(loss.data[0], floor, 1e-12);
  // Sample 1: frame 3 off by 3 cm in x and turned 0.5 rad about z; frame 0 (not a goal frame) anywhere.
  trans.data[3 * (frames + 3)] = 0.03;
  rot_z(rot.data.data() + 9 * (frames + 3), 0.5);
  trans.data[3 * frames + 1] = 1.0;
  goal_loss<double>(loss.view(), {}, {}, rot.cview(), trans.cview(), goal, 0, 1.0);
  EXPECT_NEAR(loss.data[0], floor, 1e-12);
  EXPECT_NEAR(loss.data[1], 0.03 * 0.03 / 3 / 3 + (0.5 + 2 * floor) / 3, 1e-9);
  // Goal frames before the start frame do not count (frames 3, 4 remain).
  goal_loss<double>(loss.view(), {}, {}, rot.cview(), trans.cview(), goal, 2, 1.0);
  EXPECT_NEAR(loss.data[1], 0.03 * 0.03 / 3 / 2 + (0.5 + floor) / 2, 1e-9);
  goal.location_only = true;
  goal_loss<double>(loss.view(), {}, {}, rot.cview(), trans.cview(), goal, 2, 1.0);
  EXPECT_NEAR(loss.data[1], 0.03 * 0.03 / 3 / 2, 1e-12);
  goal_loss<double>(loss.view(), {}, {}, rot.cview(), trans.cview(), goal, 5, 1.0);
  EXPECT_EQ(loss.data[1], 0.0);
}

TEST(Losses, TermsCheckShapes) {
  Buf<> rot({1, 4, 9}), trans({1, 4, 3}), loss({1});
  GoalPose goal;
  goal.trans = {0, 0, 0};
  goal.location_only = true;
  EXPECT_TRUE(contains(
      error_of([&] { goal_loss<double>(loss.view(), {}, {}, rot.cview(), trans.cview(), goal, 0, 1.0); }),
      "shape [1, 4, 9], expected [B, F, 3, 3]"));
  Buf<> rot3({2, 4, 3, 3}), trans3({2, 4, 3}), loss2({2});
  EXPECT_TRUE(contains(
      error_of([&] { goal_loss<double>(loss2.view(), {}, {}, rot3.cview(), trans3.cview(), goal, 0, 1.0); }),
      "targets for 1 samples, the batch has 2"));
  Buf<> joints({1, 5, 51, 3});
  EXPECT_TRUE(contains(error_of([&] { joint_jitter<double>(loss.view(), {}, joints.cview(), 20.0, 1.0); }),
                       "expected [B, F, 52, 3]"));
}

TEST(Losses, ReturnToStartGoals) {
  const int64_t frames = 40;
  Buf<> rot({2, frames, 3, 3}), trans({2, frames, 3});
  for (int64_t i = 0; i < 2 * frames; ++i) {
    rot_z(rot.data.data() + 9 * i, 0.01 * double(i));
    for (int c = 0; c < 3; ++c) trans.data[3 * i + c] = double(i) + 0.1 * c;
  }
  const std::vector<GoalPose> g = return_to_start_goals<double>(rot.cview(), trans.cview(), 215);
  ASSERT_EQ(g.size(), 2u);
  ASSERT_EQ(g[0].frames.size(), 28u);
  EXPECT_EQ(g[0].frames.front(), 0);
  EXPECT_EQ(g[0].frames.back(), 27);
  ASSERT_EQ(g[1].frames.size(), 22u);
  EXPECT_EQ(g[1].frames.front(), 193);
  EXPECT_EQ(g[1].frames.back(), 214);
  for (const GoalPose& p : g)
    for (int b = 0; b < 2; ++b) {
      EXPECT_EQ(p.trans[3 * b], double(b * frames + 1));
      EXPECT_EQ(p.rot[9 * b + 1], rot.data[9 * (b * frames + 1) + 1]);
    }
  EXPECT_TRUE(contains(error_of([&] { return_to_start_goals<double>(rot.cview(), trans.cview(), 215, 40); }),
                       "source frame"));
}

TEST(Losses, ObjectStatic) {
  const int64_t frames = 8;
  Buf<> rot({1, frames, 3, 3}), trans({1, frames, 3}), contacts({1, frames, kAnchors});
  for (int64_t f = 0; f < frames; ++f) rot_z(rot.data.data() + 9 * f, 0.3);
  Buf<> loss({1});
  object_static<double>(loss.view(), {}, {}, rot.cview(), trans.cview(), contacts.cview(), 1.0);
  EXPECT_EQ(loss.data[0], 0.0);
  // Moving 1 cm/frame in x and turning 0.02 rad/frame about z; contact at frames 3 and 6 leaves the
  // runs 0-2 (3 frames), 4-5 (2 frames) and 7 (1 frame: ignored).
  for (int64_t f = 0; f < frames; ++f) {
    trans.data[3 * f] = 0.01 * double(f);
    rot_z(rot.data.data() + 9 * f, 0.3 + 0.02 * double(f));
  }
  contacts.data[3 * kAnchors + 12] = 0.7;
  contacts.data[6 * kAnchors + 59] = 0.51;
  const double run1 = (0.01 + 0.02) / 9 + (0.02 + 0.04) / 9, run2 = 0.01 / 6 + 0.02 / 6;
  Buf<> dt({1, frames, 3}), dr({1, frames, 3, 3});
  object_static<double>(loss.view(), dr.view(), dt.view(), rot.cview(), trans.cview(), contacts.cview(), 1.0);
  EXPECT_NEAR(loss.data[0], run1 + run2, 1e-9);
  // L1: each moving frame pulls back by 1/n per component; the run's first frame by the rest.
  EXPECT_NEAR(dt.data[3 * 1], 1.0 / 9, 1e-12);
  EXPECT_NEAR(dt.data[3 * 0], -2.0 / 9, 1e-12);
  EXPECT_NEAR(dt.data[3 * 5], 1.0 / 6, 1e-12);
  EXPECT_EQ(dt.data[3 * 7], 0.0);
  EXPECT_EQ(dt.data[3 * 3], 0.0);
  // A contact value of exactly 0.5 is not contact: frames 5-7 join one run.
  contacts.data[6 * kAnchors + 59] = 0.5;
  object_static<double>(loss.view(), {}, {}, rot.cview(), trans.cview(), contacts.cview(), 1.0);
  EXPECT_NEAR(loss.data[0], run1 + (0.01 + 0.02 + 0.03) / 12 + (0.02 + 0.04 + 0.06) / 12, 1e-9);
}

// ---- joints ----

TEST(Losses, JitterIsZeroForConstantVelocityAndAccelerationAndRmsOfTheJerk) {
  const int64_t frames = 12;
  Buf<> j({1, frames, kJoints, 3});
  for (int64_t f = 0; f < frames; ++f)
    for (int k = 0; k < kJoints; ++k)
      for (int c = 0; c < 3; ++c)
        j.data[(f * kJoints + k) * 3 + c] =
            0.1 * k + 0.02 * c + 0.03 * double(f) + 0.004 * double(f * f) * (c == 1);
  Buf<> loss({1}), d({1, frames, kJoints, 3});
  joint_jitter<double>(loss.view(), d.view(), j.cview(), 20.0, 1.0);
  EXPECT_NEAR(loss.data[0], 0.0, 1e-9);
  for (double x : d.data) EXPECT_EQ(x, 0.0);
  // One joint on x = a t^3 (t in seconds): jerk 6a everywhere; sqrt of the mean over the 52 joints.
  const double a = 0.5;
  for (int64_t f = 0; f < frames; ++f) j.data[(f * kJoints + 20) * 3] += a * std::pow(double(f) / 20.0, 3);
  joint_jitter<double>(loss.view(), {}, j.cview(), 20.0, 1.0);
  EXPECT_NEAR(loss.data[0], 6 * a / std::sqrt(double(kJoints)), 1e-7);
  // Below 0.01 m/s^3 the jerk counts as 0.
  Buf<> small({1, frames, kJoints, 3});
  for (int64_t f = 0; f < frames; ++f)
    small.data[(f * kJoints + 3) * 3] = 0.001 * std::pow(double(f) / 20.0, 3);
  joint_jitter<double>(loss.view(), {}, small.cview(), 20.0, 1.0);
  EXPECT_EQ(loss.data[0], 0.0);
}

TEST(Losses, FootSkateOfASlidingPlantedFoot) {
  const int64_t frames = 10;
  Buf<> j({1, frames, kJoints, 3});
  const auto foot = [&](int64_t f, int k) { return j.data.data() + (f * kJoints + k) * 3; };
  for (int64_t f = 0; f < frames; ++f) {
    foot(f, body::kLeftFoot)[0] = 0.01 * double(f);  // planted, sliding 1 cm per frame
    foot(f, body::kLeftFoot)[2] = 0.03;
    foot(f, body::kRightFoot)[2] = 0.03 + 0.001 * double(f % 2);  // planted, still
  }
  Buf<> loss({1}), d({1, frames, kJoints, 3});
  foot_skate<double>(loss.view(), d.view(), j.cview(), 1.0);
  EXPECT_NEAR(loss.data[0], 9 * 0.01 / (18 * 2), 1e-12);
  EXPECT_NEAR(d.data[(0 * kJoints + body::kLeftFoot) * 3], -1.0 / 36, 1e-12);
  // The right foot lifted 5 cm at frame 5: its pairs (4, 5) and (5, 6) leave the mean.
  foot(5, body::kRightFoot)[2] = 0.08;
  foot_skate<double>(loss.view(), {}, j.cview(), 1.0);
  EXPECT_NEAR(loss.data[0], 9 * 0.01 / (16 * 2), 1e-12);
  // Both feet in the air except one frame: no pair, 0.
  for (int64_t f = 1; f < frames; ++f)
    foot(f, body::kLeftFoot)[2] = foot(f, body::kRightFoot)[2] = 0.3 + 0.1 * double(f);
  foot_skate<double>(loss.view(), {}, j.cview(), 1.0);
  EXPECT_EQ(loss.data[0], 0.0);
}

TEST(Losses, FootPlantOfAGlideAndOfAStep) {
  const int64_t frames = 10;
  Buf<> j({1, frames, kJoints, 3});
  const auto ankle = [&](int64_t f, int k) { return j.data.data() + (f * kJoints + k) * 3; };
  for (int64_t f = 0; f < frames; ++f) {
    ankle(f, body::kLeftAnkle)[0] = 0.01 * double(f);  // planted, gliding 1 cm per frame
    ankle(f, body::kLeftAnkle)[2] = 0.08;
    ankle(f, body::kRightAnkle)[1] = 0.3;  // planted, still
    ankle(f, body::kRightAnkle)[2] = 0.08 + 0.002 * double(f % 2);
  }
  Buf<> loss({1}), d({1, frames, kJoints, 3});
  foot_plant<double>(loss.view(), d.view(), j.cview(), 1.0);
  // The glide: offsets 0.01 (f - 4.5); the still foot adds 0 over its 10 frames.
  double sum = 0;
  for (int64_t f = 0; f < frames; ++f) sum += std::pow(0.01 * (double(f) - 4.5), 2);
  const double value = std::sqrt(sum / 20);
  EXPECT_NEAR(loss.data[0], value, 1e-12);
  EXPECT_NEAR(d.data[(0 * kJoints + body::kLeftAnkle) * 3], -0.045 / (20 * value), 1e-12);
  EXPECT_NEAR(d.data[(0 * kJoints + body::kRightAnkle) * 3 + 1], 0.0, 1e-12);
  // A step instead: the left ankle still for 4 frames, in the air for 2, still again 20 cm on.
  for (int64_t f = 0; f < frames; ++f) {
    ankle(f, body::kLeftAnkle)[0] = f < 5 ? 0.0 : 0.2;
    ankle(f, body::kLeftAnkle)[2] = (f == 4 || f == 5) ? 0.15 : 0.08;
  }
  foot_plant<double>(loss.view(), {}, j.cview(), 1.0);
  EXPECT_NEAR(loss.data[0], 0.0, 1e-12) << "a step costs nothing";
  // The same displacement with the foot down throughout is a glide.
  ankle(4, body::kLeftAnkle)[2] = ankle(5, body::kLeftAnkle)[2] = 0.08;
  foot_plant<double>(loss.view(), {}, j.cview(), 1.0);
  EXPECT_NEAR(loss.data[0], std::sqrt(10 * 0.01 / 20), 1e-12);
  // Both ankles in the air but for single frames: no stretch, 0.
  for (int64_t f = 1; f < frames; ++f)
    ankle(f, body::kLeftAnkle)[2] = ankle(f, body::kRightAnkle)[2] = 0.3 + 0.1 * double(f);
  foot_plant<double>(loss.view(), {}, j.cview(), 1.0);
  EXPECT_EQ(loss.data[0], 0.0);
}

TEST(Losses, FeetFloorContact) {
  Buf<> j({1, 2, kJoints, 3});
  j.data[(0 * kJoints + body::kLeftFoot) * 3 + 2] = 0.05;
  j.data[(0 * kJoints + body::kRightFoot) * 3 + 2] = 0.03;
  j.data[(1 * kJoints + body::kLeftFoot) * 3 + 2] = 0.0;
  j.data[(1 * kJoints + body::kRightFoot) * 3 + 2] = 0.4;
  Buf<> loss({1}), d({1, 2, kJoints, 3});
  feet_floor_contact<double>(loss.view(), d.view(), j.cview(), 1.0);
  EXPECT_NEAR(loss.data[0], (0.01 * 0.01 + 0.02 * 0.02) / 2, 1e-12);
  EXPECT_NEAR(d.data[(0 * kJoints + body::kRightFoot) * 3 + 2], 0.01, 1e-12);
  EXPECT_EQ(d.data[(0 * kJoints + body::kLeftFoot) * 3 + 2], 0.0);
  EXPECT_NEAR(d.data[(1 * kJoints + body::kLeftFoot) * 3 + 2], -0.02, 1e-12);
}

// ---- the object out of the legs and torso ----

// The rest pose's joints [1, 1, 52, 3] and identity global rotations.
struct RestBones {
  Buf<> joints{{1, 1, kJoints, 3}}, grot{{1, 1, kJoints, 9}};
  RestBones() {
    std::copy(builtin().rest_joints.begin(), builtin().rest_joints.end(), joints.data.begin());
    for (int j = 0; j < kJoints; ++j)
      for (int i = 0; i < 3; ++i) grot.data[j * 9 + 4 * i] = 1;
  }
  CView<float> rest() const { return {builtin().rest_joints.data(), {kJoints, 3}}; }
};

// Every capsule of the built-in body lies inside its rest mesh: points on each capsule's surface
// (its axis' 11 points x 64 directions each) are inside the body or within 5 mm of its surface (the
// low-poly body's flat faces cut the round limb: measured up to 4.2 mm, at the pelvis), every joint
// of kCapsuleJoints has one, and they are the size of the parts they stand for.
TEST(BodyObject, CapsulesLieInsideTheRestBody) {
  const std::vector<BodyCapsule> caps = body_capsules(builtin());
  for (int joint : kCapsuleJoints)
    EXPECT_TRUE(std::any_of(caps.begin(), caps.end(), [&](const BodyCapsule& c) { return c.joint == joint; }))
        << body::kJointNames[joint];
  const geometry::Scene body(geometry::Mesh{builtin().rest_vertices, builtin().faces});
  for (const BodyCapsule& c : caps) {
    // The neck's capsule is 2.5 cm thick, the head's spheres at least 2 cm; a limb's or the torso's 3 cm.
    EXPECT_GT(c.radius, c.joint == 12 || c.a == c.b ? 0.02 : 0.03) << body::kJointNames[c.joint];
    EXPECT_LT(c.radius, 0.12) << body::kJointNames[c.joint];
    int outside = 0, total = 0;
    for (int s = 0; s <= 10; ++s)
      for (int k = 0; k < 64; ++k) {
        // A direction on the sphere (a spiral), the point at the radius from the axis point.
        const double z = 1 - 2 * (k + 0.5) / 64, phi = 2.39996 * k, rho = std::sqrt(1 - z * z);
        const double dir[3] = {rho * std::cos(phi), rho * std::sin(phi), z};
        geometry::Vec3f p;
        for (int i = 0; i < 3; ++i)
          p[i] = float(c.a[i] + (c.b[i] - c.a[i]) * s / 10.0 + 0.999 * c.radius * dir[i]);
        outside += !body.inside(p) && body.signed_distance(p) > 0.005f, ++total;
      }
    EXPECT_EQ(outside, 0) << body::kJointNames[c.joint] << ": " << outside << " of " << total << " outside";
  }
}

// The head is round: spheres, which reach within 1.2 cm of 90 % of the vertices of its front (the
// face, where a cup is drunk from; the part's single sphere stopped 2.7 cm short of it) and within
// 3 cm of all (the nose and lips stand out), and a point 3 cm behind the mouth is inside them and
// pushed out forward.
TEST(BodyObject, TheHeadsSpheresReachTheFace) {
  const std::vector<BodyCapsule> caps = body_capsules(builtin());
  std::vector<BodyCapsule> head;
  std::copy_if(caps.begin(), caps.end(), std::back_inserter(head),
               [](const BodyCapsule& c) { return c.joint == body::kHead; });
  ASSERT_GE(head.size(), 2u);
  for (const BodyCapsule& c : head) EXPECT_EQ(c.a, c.b);
  const auto reach = [&](const double* p) {  // the least distance from p to a sphere's surface
    double d = 1e9;
    for (const BodyCapsule& c : head)
      d = std::min(d, std::hypot(p[0] - c.a[0], p[1] - c.a[1], p[2] - c.a[2]) - c.radius);
    return d;
  };
  const body::BodyModel& m = builtin();
  const std::array<double, 3> mouth = body::rest_mouth_point(m);
  int face = 0, near = 0;
  for (int64_t v = 0; v < m.num_vertices(); ++v) {
    const float* p = m.rest_vertices.data() + 3 * v;
    if (body::dominant_joint(m, v) != body::kHead || p[1] < mouth[1] - 0.03) continue;
    const double x[3] = {p[0], p[1], p[2]};
    EXPECT_LT(reach(x), 0.03) << "vertex " << v;
    near += reach(x) < 0.012, ++face;
  }
  EXPECT_GT(face, 20);
  EXPECT_GE(near, 0.9 * face);
  RestBones bones;
  Buf<> pts({1, 1, 1, 3}), loss({1}), dp(pts.shape);
  for (int i = 0; i < 3; ++i) pts.data[i] = mouth[i] - (i == 1 ? 0.03 : 0.0);
  object_in_body<double>(loss.view(), {}, {}, dp.view(), bones.joints.cview(), bones.grot.cview(),
                         bones.rest(), pts.cview(), head, 1.0);
  EXPECT_GT(loss.data[0], 0.002);
  EXPECT_LT(dp.data[1], 0);  // lowering it moves the point to +y, out of the face
}

// A cluster of object points on the right thigh's axis, in the rest pose: the value is the depth
// (radius minus the points' distance to the axis), the gradient pushes the thigh away from them and
// the points out; the same points beside the body give 0.
TEST(BodyObject, AnObjectInTheThighIsPushedOut) {
  const std::vector<BodyCapsule> caps = body_capsules(builtin());
  const auto thigh =
      std::find_if(caps.begin(), caps.end(), [](const BodyCapsule& c) { return c.joint == 2; });
  ASSERT_NE(thigh, caps.end());
  RestBones bones;
  Buf<> pts({1, 1, 4, 3});
  const double off[4][3] = {{0.01, 0, 0}, {0.01, 0.005, 0}, {0.01, -0.005, 0}, {0.01, 0, 0.005}};
  double expected = 0;
  for (int n = 0; n < 4; ++n) {
    for (int i = 0; i < 3; ++i) pts.data[n * 3 + i] = 0.5 * (thigh->a[i] + thigh->b[i]) + off[n][i];
    double d2 = 0;  // distance to the axis: the mid-point's offset minus its part along the axis
    double e[3], ee = 0, along = 0;
    for (int i = 0; i < 3; ++i) e[i] = thigh->b[i] - thigh->a[i], ee += e[i] * e[i];
    for (int i = 0; i < 3; ++i) along += off[n][i] * e[i] / ee;
    for (int i = 0; i < 3; ++i) d2 += std::pow(off[n][i] - along * e[i], 2);
    expected += (thigh->radius - std::sqrt(d2)) / 4;
  }
  // Only the thigh: the other capsules are kept out of the check by giving it alone.
  const std::vector<BodyCapsule> one = {*thigh};
  Buf<> loss({1}), dj(bones.joints.shape), dg(bones.grot.shape), dp(pts.shape);
  object_in_body<double>(loss.view(), dj.view(), dg.view(), dp.view(), bones.joints.cview(),
                         bones.grot.cview(), bones.rest(), pts.cview(), one, 1.0);
  EXPECT_NEAR(loss.data[0], expected, 1e-12);
  // The points sit at +x of the axis: lowering the loss moves them to +x and the hip joint to -x.
  for (int n = 0; n < 4; ++n) EXPECT_LT(dp.data[n * 3], 0);
  EXPECT_GT(dj.data[2 * 3], 0);
  for (int j = 0; j < kJoints; ++j)
    if (j != 2)
      for (int i = 0; i < 3; ++i) EXPECT_EQ(dj.data[j * 3 + i], 0);
  for (int n = 0; n < 4; ++n) pts.data[n * 3] += 0.5;  // half a metre to the side
  object_in_body<double>(loss.view(), {}, {}, {}, bones.joints.cview(), bones.grot.cview(), bones.rest(),
                         pts.cview(), caps, 1.0);
  EXPECT_EQ(loss.data[0], 0);
}

// ---- timing ----

// Every phase-2 term, forward and gradient, for 100 frames of the built-in body (the segment; 101
// joint frames), the right hand grasping into a 3000-face mug.
TEST(Losses, Phase2Timing) {
  const BodyLossVertices& l = builtin_layout();
  const int64_t frames = 100;
  Buf<float> v({1, frames, l.size(), 3}), rot({1, frames, 3, 3}), trans({1, frames, 3});
  Buf<float> targets({1, frames, kAnchors, 3}), contacts({1, frames, kAnchors}, 0.9f),
      joints({1, frames + 1, kJoints, 3});
  const geometry::Mesh mug =
      geometry::decimate(geometry::load_mesh(std::string(HOIDINI_ASSETS_DIR) + "/mug.ply").mesh, 3000).mesh;
  // The mug's centre 3 cm below the right palm's anchors, sliding 2 mm per frame across the hand.
  std::array<double, 3> palm{0, 0, 0};
  for (int a = 30; a < 60; ++a)
    for (int c = 0; c < 3; ++c) palm[c] += builtin().rest_vertices[3 * builtin().anchors[a] + c] / 30.0;
  for (int64_t f = 0; f < frames; ++f) {
    for (int64_t r = 0; r < l.size(); ++r)
      for (int c = 0; c < 3; ++c)
        v.data[(f * l.size() + r) * 3 + c] = builtin().rest_vertices[3 * l.ids[r] + c];
    double r9[9];
    rot_z(r9, 0.02 * double(f));
    std::copy(r9, r9 + 9, rot.data.begin() + 9 * f);
    trans.data[3 * f] = float(palm[0] - 0.1 + 0.002 * double(f));
    trans.data[3 * f + 1] = float(palm[1]);
    trans.data[3 * f + 2] = float(palm[2] - 0.07);
    for (int a = 0; a < kAnchors; ++a)
      for (int c = 0; c < 3; ++c)
        targets.data[(f * kAnchors + a) * 3 + c] = v.data[(f * l.size() + l.anchors[a]) * 3 + c] + 0.01f;
  }
  for (int64_t f = 0; f <= frames; ++f)
    for (int k = 0; k < kJoints; ++k)
      for (int c = 0; c < 3; ++c)
        joints.data[(f * kJoints + k) * 3 + c] =
            builtin().rest_joints[3 * k + c] + 0.001f * float(f * f % 7) * float(c + 1);
  const auto t_build = std::chrono::steady_clock::now();
  const HandPenetration pen(l, mug);
  const double build =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_build).count();
  const geometry::Table table = geometry::Table::canonical();
  Buf<float> dv({1, frames, l.size(), 3}), dj({1, frames + 1, kJoints, 3}), loss({1});
  size_t hits = 0;
  const auto run = [&] {
    contact_loss<float>(loss.view(), dv.view(), v.cview(), l, targets.cview(), contacts.cview(), 0.95f);
    const PenetrationSelection sel = pen.select<float>(v.cview(), rot.cview(), trans.cview());
    hits = sel.hits.size();
    pen.evaluate<float>(loss.view(), dv.view(), v.cview(), rot.cview(), trans.cview(), sel, 0.05f);
    body_above_table<float>(loss.view(), dv.view(), v.cview(), l, table, 0.2f);
    torso_side_table<float>(loss.view(), dv.view(), v.cview(), l, table, 0.2f);
    joint_jitter<float>(loss.view(), dj.view(), joints.cview(), 20.0, 8e-5f);
    foot_skate<float>(loss.view(), dj.view(), joints.cview(), 0.5f);
  };
  run();
  EXPECT_GT(hits, 0u);
  const auto time_of = [&](auto&& fn) {
    double best = 1e30;
    for (int i = 0; i < 5; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      fn();
      best = std::min(
          best, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    return best;
  };
  const double all = time_of(run);
  const double select = time_of([&] { pen.select<float>(v.cview(), rot.cview(), trans.cview()); });
  const double contact = time_of([&] {
    contact_loss<float>(loss.view(), dv.view(), v.cview(), l, targets.cview(), contacts.cview(), 0.95f);
  });
  const double tables = time_of([&] {
    body_above_table<float>(loss.view(), dv.view(), v.cview(), l, table, 0.2f);
    torso_side_table<float>(loss.view(), dv.view(), v.cview(), l, table, 0.2f);
  });
  const double joint_terms = time_of([&] {
    joint_jitter<float>(loss.view(), dj.view(), joints.cview(), 20.0, 8e-5f);
    foot_skate<float>(loss.view(), dj.view(), joints.cview(), 0.5f);
  });
  // The object-in-body term on 1000 of the mug's points: by the palm (every capsule culled by the
  // points' bound) and at the right thigh (every point tested against every capsule).
  const std::vector<BodyCapsule> caps = body_capsules(builtin());
  Buf<float> bones({1, frames, kJoints, 3}), grot({1, frames, kJoints, 9}), dbones(bones.shape),
      dgrot(grot.shape);
  const int64_t N = std::min<int64_t>(1000, mug.num_vertices());
  Buf<float> pts({1, frames, N, 3}), rest_pts({N, 3});
  std::copy_n(mug.vertices.begin(), 3 * N, rest_pts.data.begin());
  for (int64_t f = 0; f < frames; ++f)
    for (int k = 0; k < kJoints; ++k) {
      std::copy_n(builtin().rest_joints.begin() + 3 * k, 3, bones.data.begin() + (f * kJoints + k) * 3);
      for (int i = 0; i < 3; ++i) grot.data[(f * kJoints + k) * 9 + 4 * i] = 1;
    }
  const CView<float> rest_joints(builtin().rest_joints.data(), {kJoints, 3});
  const auto object_term = [&] {
    pose_points<float>(pts.view(), rot.cview(), trans.cview(), rest_pts.cview());
    object_in_body<float>(loss.view(), dbones.view(), dgrot.view(), {}, bones.cview(), grot.cview(),
                          rest_joints, pts.cview(), caps, 30.0f);
  };
  const double object_near_hand = time_of(object_term);
  const std::array<float, 3> saved{trans.data[0], trans.data[1], trans.data[2]};
  for (int64_t f = 0; f < frames; ++f)
    for (int c = 0; c < 3; ++c)
      trans.data[3 * f + c] = 0.5f * (builtin().rest_joints[3 * 2 + c] + builtin().rest_joints[3 * 5 + c]);
  const double object_in_thigh = time_of(object_term);
  object_term();
  EXPECT_GT(loss.data[0], 0) << "the mug in the thigh";
  for (int64_t f = 0; f < frames; ++f)
    trans.data[3 * f] = saved[0] + 0.002f * float(f), trans.data[3 * f + 1] = saved[1],
                   trans.data[3 * f + 2] = saved[2];
  for (int64_t f = 0; f < frames; ++f) trans.data[3 * f] += 1.0f;  // the mug 1 m away: nothing to test
  const double select_far = time_of([&] { pen.select<float>(v.cview(), rot.cview(), trans.cview()); });
  std::printf(
      "phase-2 terms, 100 frames, built-in body, %d threads: all %.2f ms; penetration select %.2f ms (%zu "
      "points inside the mug; %.2f ms with the mug out of reach), contact %.3f ms, tables %.2f ms, jitter + "
      "foot skate %.3f ms; building the term for the 3000-face mug %.1f ms; object in body %.3f ms by the "
      "hand, %.2f ms in the thigh\n",
      omp_get_max_threads(), all, select, hits, select_far, contact, tables, joint_terms, build,
      object_near_hand, object_in_thigh);
}

}  // namespace
}  // namespace hoidini::test
