// Finite-difference checks in double of every DNO loss term (core/losses). Each term is checked on
// L = w sum_b loss_b with the gradient buffers pre-filled with noise (the terms add to them), at
// inputs away from the hinges' kinks; the penetration term's selection (inside points, closest
// faces and barycentrics) is computed once and held fixed, as the backward holds it.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "body/kinematics.h"
#include "body/rotations.h"
#include "body/skeleton.h"
#include "geometry/table.h"
#include "losses/body_object.h"
#include "losses/contact.h"
#include "losses/motion_losses.h"
#include "losses/mouth.h"
#include "losses/object_losses.h"
#include "losses/penetration.h"
#include "losses/release.h"
#include "losses/scene_losses.h"
#include "support/buffer.h"
#include "support/gradcheck.h"
#include "support/loss_fixture.h"
#include "support/meshes.h"

namespace hoidini::test {
namespace {

using namespace hoidini::losses;
using nn::Shape;

constexpr double kW = 0.7;  // the grad_scale of every check

// A gradient buffer pre-filled with noise, and the part the term added.
struct Grad {
  Buf buf, prior;
  Grad(Shape s, nn::Rng& rng) : buf(randn(s, rng)), prior(buf) {}
  Buf added() const {
    Buf out = buf;
    for (size_t i = 0; i < out.data.size(); ++i) out.data[i] -= prior.data[i];
    return out;
  }
};

double total(const Buf& loss) {
  double s = 0;
  for (double x : loss.data) s += x;
  return kW * s;
}

// Rotations [n, 3, 3] whose quaternion components are all at least 0.1 in magnitude (matrix ->
// axis-angle is smooth there).
Buf regular_rotations(int64_t n, nn::Rng& rng) {
  Buf r({n, 3, 3});
  for (int64_t i = 0; i < n; ++i) {
    double q[4];
    do {
      double s = 0;
      for (double& x : q) x = rng.normal(), s += x * x;
      for (double& x : q) x = (q[0] < 0 ? -x : x) / std::sqrt(s);
    } while (std::min({std::abs(q[0]), std::abs(q[1]), std::abs(q[2]), std::abs(q[3])}) < 0.1);
    body::quaternion_to_matrix(r.data.data() + 9 * i, q);
  }
  return r;
}

TEST(GradLosses, PosePoints) {
  nn::Rng rng(1);
  Buf rot = randn({2, 3, 3, 3}, rng), trans = randn({2, 3, 3}, rng), rest = randn({5, 3}, rng);
  const Buf r = randn({2, 3, 5, 3}, rng);
  Buf dr({2, 3, 3, 3}), dt({2, 3, 3});
  pose_points_backward<double>(dr.view(), dt.view(), r.cview(), rest.cview());
  Buf out({2, 3, 5, 3});
  auto loss = [&] {
    pose_points<double>(out.view(), rot.cview(), trans.cview(), rest.cview());
    return dot(r.cview(), out.cview());
  };
  EXPECT_EQ(check_gradients(loss, {{"rot", rot.view(), dr.cview()}, {"trans", trans.view(), dt.cview()}}),
            "");
}

TEST(GradLosses, ObjectAboveTable) {
  nn::Rng rng(2);
  const geometry::Table table = geometry::Table::rectangle({0.1, 0.2, 0.75}, 1.0, 0.6, 0.3);
  // Points over the top and beside it, 1-5 cm above or below the plane (away from the kink).
  Buf pts({2, 4, 30, 3});
  for (int64_t i = 0; i < 2 * 4 * 30; ++i) {
    const double h = (rng.uniform() < 0.6 ? -1 : 1) * rng.uniform(0.01, 0.05);
    pts.data[3 * i] = 0.1 + rng.uniform(-0.7, 0.7);
    pts.data[3 * i + 1] = 0.2 + rng.uniform(-0.45, 0.45);
    pts.data[3 * i + 2] = 0.75 + h;
    if (std::abs(table.edge_distance(geometry::Vec3d{pts.data[3 * i], pts.data[3 * i + 1], 0.75})) < 0.01)
      pts.data[3 * i + 2] = 0.8;  // near the footprint's edge: lift it clear of the mask's kink
  }
  Grad g(pts.shape, rng);
  Buf loss({2});
  object_above_table<double>(loss.view(), g.buf.view(), pts.cview(), table, 1, kW);
  ASSERT_GT(loss.data[0], 0);
  const Buf d = g.added();
  auto f = [&] {
    object_above_table<double>(loss.view(), {}, pts.cview(), table, 1, kW);
    return total(loss);
  };
  EXPECT_EQ(check_gradients(f, {{"points", pts.view(), d.cview()}}), "");
  // Frames before the start frame get no gradient.
  for (int64_t b = 0; b < 2; ++b)
    for (int64_t k = 0; k < 30 * 3; ++k) EXPECT_EQ(d.data[b * 4 * 90 + k], 0.0);
}

// A layout of 40 rows: rows 0-19 arms, 20-39 torso (no hands are read by the table terms).
BodyLossVertices table_layout() {
  std::array<HandSpec, 2> hands{HandSpec{cube_mesh(0.01f), {0, 1, 2}}, HandSpec{cube_mesh(0.01f), {0, 1, 2}}};
  std::vector<int32_t> arms, torso;
  for (int32_t r = 0; r < 20; ++r) arms.push_back(r), torso.push_back(20 + r);
  return synthetic_layout(40, hands, {0, 8}, arms, torso);
}

TEST(GradLosses, BodyAboveTable) {
  nn::Rng rng(3);
  const geometry::Table table = geometry::Table::canonical();
  const BodyLossVertices layout = table_layout();
  Buf v({2, 3, 40, 3});
  for (int64_t i = 0; i < 2 * 3 * 40; ++i) {
    v.data[3 * i] = rng.uniform(-0.4, 0.4);
    v.data[3 * i + 1] = rng.uniform(0.4, 0.9);
    v.data[3 * i + 2] = 0.75 + (rng.uniform() < 0.5 ? -1 : 1) * rng.uniform(0.005, 0.05);
  }
  Grad g(v.shape, rng);
  Buf loss({2});
  body_above_table<double>(loss.view(), g.buf.view(), v.cview(), layout, table, kW);
  ASSERT_GT(loss.data[1], 0);
  const Buf d = g.added();
  auto f = [&] {
    body_above_table<double>(loss.view(), {}, v.cview(), layout, table, kW);
    return total(loss);
  };
  EXPECT_EQ(check_gradients(f, {{"verts", v.view(), d.cview()}}), "");
}

TEST(GradLosses, TorsoSideTable) {
  using namespace hoidini::geometry;  // the Vec3d operators
  nn::Rng rng(4);
  const geometry::Table table = geometry::Table::rectangle({0, 0.65, 0.75}, 1.0, 0.6, 0.2);
  const BodyLossVertices layout = table_layout();
  // Torso vertices within 2 cm of the top plane, 2-18 mm inside the near edge (x along the edge).
  Buf v({2, 3, 40, 3});
  const geometry::Vec3d c0 = table.corners()[0], e = geometry::normalized(table.corners()[1] - c0),
                        m = table.edge_normal(0);
  for (int64_t i = 0; i < 2 * 3 * 40; ++i) {
    const double along = rng.uniform(0.2, 0.8), in = rng.uniform(0.002, 0.018),
                 up = rng.uniform(-0.015, 0.015);
    for (int c = 0; c < 3; ++c) v.data[3 * i + c] = c0[c] + along * e[c] + in * m[c] + (c == 2 ? up : 0);
  }
  Grad g(v.shape, rng);
  Buf loss({2});
  torso_side_table<double>(loss.view(), g.buf.view(), v.cview(), layout, table, kW);
  ASSERT_GT(loss.data[0], 0);
  const Buf d = g.added();
  auto f = [&] {
    torso_side_table<double>(loss.view(), {}, v.cview(), layout, table, kW);
    return total(loss);
  };
  EXPECT_EQ(check_gradients(f, {{"verts", v.view(), d.cview()}}), "");
}

TEST(GradLosses, GoalPose) {
  nn::Rng rng(5);
  const int64_t frames = 12;
  Buf rot = regular_rotations(2 * frames, rng), trans = randn({2, frames, 3}, rng, 0.1);
  rot.shape = {2, frames, 3, 3};
  for (bool location_only : {false, true}) {
    GoalPose goal;
    goal.frames = {0, 3, 4, 5, 9, 11, 40};  // 40 is beyond the frames given; 0 before the start
    const Buf tr = randn({2, 3}, rng, 0.1), rr = regular_rotations(2, rng);
    goal.trans = tr.data;
    goal.rot = rr.data;
    goal.location_only = location_only;
    Grad gr(rot.shape, rng), gt(trans.shape, rng);
    Buf loss({2});
    goal_loss<double>(loss.view(), gr.buf.view(), gt.buf.view(), rot.cview(), trans.cview(), goal, 2, kW);
    const Buf dr = gr.added(), dt = gt.added();
    auto f = [&] {
      goal_loss<double>(loss.view(), {}, {}, rot.cview(), trans.cview(), goal, 2, kW);
      return total(loss);
    };
    EXPECT_EQ(check_gradients(f, {{"rot", rot.view(), dr.cview()}, {"trans", trans.view(), dt.cview()}}), "")
        << "location_only " << location_only;
  }
}

TEST(GradLosses, ObjectStatic) {
  nn::Rng rng(6);
  const int64_t frames = 14;
  Buf rot = regular_rotations(2 * frames, rng), trans = randn({2, frames, 3}, rng, 0.1);
  rot.shape = {2, frames, 3, 3};
  Buf contacts({2, frames, body::kAnchors});
  // Runs without contact: sample 0 frames 0-4 and 7-13 (contact at 5, 6), sample 1 all but frame 9.
  for (int64_t f : {5, 6}) contacts.data[(0 * frames + f) * body::kAnchors + 17] = 0.9;
  contacts.data[(1 * frames + 9) * body::kAnchors + 44] = 0.6;
  contacts.data[(1 * frames + 3) * body::kAnchors + 2] = 0.45;  // below the threshold
  Grad gr(rot.shape, rng), gt(trans.shape, rng);
  Buf loss({2});
  object_static<double>(loss.view(), gr.buf.view(), gt.buf.view(), rot.cview(), trans.cview(),
                        contacts.cview(), kW);
  const Buf dr = gr.added(), dt = gt.added();
  auto f = [&] {
    object_static<double>(loss.view(), {}, {}, rot.cview(), trans.cview(), contacts.cview(), kW);
    return total(loss);
  };
  EXPECT_EQ(check_gradients(f, {{"rot", rot.view(), dr.cview()}, {"trans", trans.view(), dt.cview()}}), "");
}

TEST(GradLosses, Contact) {
  nn::Rng rng(7);
  std::array<HandSpec, 2> hands{HandSpec{cube_mesh(0.01f), {0, 1}}, HandSpec{cube_mesh(0.01f), {0, 1}}};
  const BodyLossVertices layout = synthetic_layout(70, hands, {0, 8});
  const int64_t frames = 5;
  Buf v = randn({2, frames, 70, 3}, rng, 0.05), targets = randn({2, frames, 60, 3}, rng, 0.05);
  Buf contacts({2, frames, 60});
  for (double& c : contacts.data) c = rng.uniform();
  // Sample 1's left hand has no active anchor.
  for (int64_t f = 0; f < frames; ++f)
    for (int a = 0; a < 30; ++a) contacts.data[(frames + f) * 60 + a] = 0.3;
  Grad g(v.shape, rng);
  Buf loss({2});
  contact_loss<double>(loss.view(), g.buf.view(), v.cview(), layout, targets.cview(), contacts.cview(), kW);
  const Buf d = g.added();
  auto f = [&] {
    contact_loss<double>(loss.view(), {}, v.cview(), layout, targets.cview(), contacts.cview(), kW);
    return total(loss);
  };
  EXPECT_EQ(check_gradients(f, {{"verts", v.view(), d.cview()}}), "");
}

// Anchors 3-15 mm outside the faces of a posed box (within the 2 cm clearance), a few inside it and
// some in unmasked frames; the selection (which anchors, their closest points) is frozen at the base
// point, as the backward freezes it.
TEST(GradLosses, ReleaseFrozenSelection) {
  nn::Rng rng(12);
  std::array<HandSpec, 2> hands{HandSpec{cube_mesh(0.01f), {0, 1}}, HandSpec{cube_mesh(0.01f), {0, 1}}};
  const BodyLossVertices layout = synthetic_layout(70, hands, {0, 8});
  const float h = 0.04f;
  const geometry::Scene object(cube_mesh(h));
  const int64_t B = 2, F = 4;
  Buf rot = regular_rotations(B * F, rng), trans = randn({B, F, 3}, rng, 0.2);
  rot.shape = Shape{B, F, 3, 3};
  Buf v = randn({B, F, 70, 3}, rng, 0.3);
  for (int64_t bf = 0; bf < B * F; ++bf)
    for (int a = 0; a < 60; ++a) {
      // On the face of axis a % 3, side by a's parity; a fifth of them inside the box.
      const int axis = a % 3;
      double p[3] = {rng.uniform(-0.8, 0.8) * h, rng.uniform(-0.8, 0.8) * h, rng.uniform(-0.8, 0.8) * h};
      p[axis] = ((a / 3) % 2 ? 1 : -1) * (a % 5 == 0 ? 0.5 * h : h + rng.uniform(0.003, 0.015));
      const geometry::Vec3d w = geometry::posed_point(rot.data.data() + 9 * bf, trans.data.data() + 3 * bf, p);
      for (int c = 0; c < 3; ++c) v.data[(bf * 70 + layout.anchors[a]) * 3 + c] = w[c];
    }
  const uint8_t both = kReleaseBoth;
  const std::vector<uint8_t> mask = {0, both, both, both, both, 0, both, 0};
  const std::vector<ReleasePoint> points =
      release_select<double>(v.cview(), layout, rot.cview(), trans.cview(), object, mask, kReleaseClearance);
  // 48 of 60 anchors outside, in 5 masked frames.
  EXPECT_EQ(points.size(), 5u * 48);
  for (const ReleasePoint& p : points) EXPECT_TRUE(mask[size_t(p.batch * F + p.frame)]);
  // One hand masked: only its anchors (24 of its 30 outside), over 30 anchors per frame.
  const std::vector<uint8_t> one = {0, kReleaseLeft, 0, 0, kReleaseRight, 0, 0, 0};
  const std::vector<ReleasePoint> hand =
      release_select<double>(v.cview(), layout, rot.cview(), trans.cview(), object, one, kReleaseClearance);
  EXPECT_EQ(hand.size(), 2u * 24);
  for (const ReleasePoint& p : hand) EXPECT_EQ(p.anchor < 30, p.batch * F + p.frame == 1) << p.anchor;
  Buf per_hand({B});
  release_loss<double>(per_hand.view(), {}, v.cview(), layout, hand, one, kReleaseClearance, kW);
  double sum = 0;  // frame 1's left hand, as the loss of sample 0 over its 30 masked anchors
  for (const ReleasePoint& p : hand) {
    if (p.batch != 0) continue;
    const double* x = v.data.data() + ((p.batch * F + p.frame) * 70 + layout.anchors[p.anchor]) * 3;
    const double d = std::hypot(x[0] - p.surface[0], x[1] - p.surface[1], x[2] - p.surface[2]);
    sum += std::pow(std::max(0.0, kReleaseClearance - d), 2);
  }
  EXPECT_NEAR(per_hand.data[0], std::sqrt(sum / 30), 1e-12);
  Grad g(v.shape, rng);
  Buf loss({B});
  release_loss<double>(loss.view(), g.buf.view(), v.cview(), layout, points, mask, kReleaseClearance, kW);
  ASSERT_GT(loss.data[0], 0.005);
  ASSERT_LT(loss.data[0], kReleaseClearance);
  const Buf d = g.added();
  auto f = [&] {
    release_loss<double>(loss.view(), {}, v.cview(), layout, points, mask, kReleaseClearance, kW);
    return total(loss);
  };
  EXPECT_EQ(check_gradients(f, {{"verts", v.view(), d.cview()}}), "");
}

// Two sphere "hands" with a cap on their surface facing each other, overlapping each other and a
// bigger sphere object; the selection is frozen at the base point.
TEST(GradLosses, HandPenetrationFrozenSelection) {
  const geometry::Mesh sphere = icosphere(0.02f, 1);
  // The cap replaces vertex 0; its rim is vertex 0's ring of neighbours.
  std::vector<int32_t> ring;
  for (int64_t f = 0; f < sphere.num_faces(); ++f) {
    const int32_t* t = sphere.face(f);
    for (int k = 0; k < 3; ++k)
      if (t[k] == 0)
        for (int j : {1, 2}) {
          const int32_t n = t[(k + j) % 3];
          if (std::find(ring.begin(), ring.end(), n) == ring.end()) ring.push_back(n);
        }
  }
  const int32_t nv = static_cast<int32_t>(sphere.num_vertices());
  std::array<HandSpec, 2> hands{HandSpec{sphere, ring, 0}, HandSpec{sphere, ring, 0}};
  const BodyLossVertices layout = synthetic_layout(2 * nv, hands, {0, nv});
  const HandPenetration pen(layout, icosphere(0.05f, 2));

  const float* d0 = sphere.vertex(0);
  const double u[3] = {d0[0] / 0.02, d0[1] / 0.02, d0[2] / 0.02};  // unit direction of the caps
  const double id[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, half_turn[9] = {-1, 0, 0, 0, -1, 0, 0, 0, 1};
  const int64_t frames = 2;
  Buf v({2, frames, 2 * nv, 3});
  Buf rot({2, frames, 3, 3}), trans({2, frames, 3});
  nn::Rng rng(8);
  for (int64_t i = 0; i < 2 * frames; ++i) {
    // Right hand B at c, left hand A turned half about z at c + 0.03 u: the caps face each other.
    const std::array<double, 3> c{0.06 + 0.003 * double(i), 0.001 * double(i), 0.01};
    std::vector<double> fv(static_cast<size_t>(3 * 2 * nv));
    place_mesh(fv, sphere, nv, id, c);
    place_mesh(fv, sphere, 0, half_turn, {c[0] + 0.03 * u[0], c[1] + 0.03 * u[1], c[2] + 0.03 * u[2]});
    std::copy(fv.begin(), fv.end(), v.data.begin() + i * 3 * 2 * nv);
    // The object: the 5 cm sphere, turned, near the origin, overlapping the right hand.
    const Buf r = regular_rotations(1, rng);
    std::copy(r.data.begin(), r.data.end(), rot.data.begin() + 9 * i);
    for (int k = 0; k < 3; ++k) trans.data[3 * i + k] = 0.01 * rng.normal();
  }
  const PenetrationSelection sel = pen.select<double>(v.cview(), rot.cview(), trans.cview());
  int by_pair[kPenetrationPairs] = {}, cap_in_face = 0, cap_point = 0;
  for (const PenetrationHit& h : sel.hits) {
    ++by_pair[int(h.pair)];
    const auto [a, b] = losses::pair_hands(h.pair);
    if (a < 0) continue;
    cap_point += h.point == static_cast<int32_t>(layout.hands[a].vertices.size());
    if (b >= 0) {
      const auto& hb = layout.hands[b];
      for (int k = 0; k < 3; ++k)
        cap_in_face += hb.faces[3 * h.face + k] == static_cast<int32_t>(hb.vertices.size());
    }
  }
  EXPECT_GT(by_pair[1], 0);  // right in object
  EXPECT_GT(by_pair[2], 0);  // left in right
  EXPECT_GT(by_pair[3], 0);  // right in left
  EXPECT_GT(by_pair[5], 0);  // object in right
  EXPECT_GT(cap_point, 0);
  EXPECT_GT(cap_in_face, 0);

  Grad g(v.shape, rng);
  Buf loss({2});
  pen.evaluate<double>(loss.view(), g.buf.view(), v.cview(), rot.cview(), trans.cview(), sel, kW);
  ASSERT_GT(loss.data[0], 0);
  const Buf d = g.added();
  auto f = [&] {
    pen.evaluate<double>(loss.view(), {}, v.cview(), rot.cview(), trans.cview(), sel, kW);
    return total(loss);
  };
  GradCheckOptions opt;
  opt.full_check_limit = 1000;
  opt.sampled_indices = 400;
  EXPECT_EQ(check_gradients(f, {{"verts", v.view(), d.cview()}}, opt), "");
}

// Two capsules on posed bones (random joints and rotations) and object points placed around each:
// inside it along its axis and beyond its ends (the clamped closest point), and outside, every one
// at least 1 cm from the surface (the inside sets do not change under the differences).
TEST(GradLosses, ObjectInBody) {
  nn::Rng rng(13);
  const int64_t B = 2, F = 2, N = 12;
  std::vector<float> rest(body::kJoints * 3);
  for (float& x : rest) x = float(0.3 * rng.normal());
  std::vector<BodyCapsule> caps(2);
  caps[0] = {1, {0.0, 0.0, 0.5}, {0.0, 0.05, 0.1}, 0.06};
  caps[1] = {4, {0.2, 0.0, 0.1}, {0.25, 0.1, 0.1}, 0.04};
  Buf joints = randn({B, F, body::kJoints, 3}, rng, 0.3);
  Buf grot({B, F, body::kJoints, 9});
  const Buf r = regular_rotations(B * F * body::kJoints, rng);
  std::copy(r.data.begin(), r.data.end(), grot.data.begin());
  Buf pts({B, F, N, 3});
  for (int64_t bf = 0; bf < B * F; ++bf)
    for (int64_t n = 0; n < N; ++n) {
      const BodyCapsule& c = caps[n % 2];
      const double* g = grot.data.data() + (bf * body::kJoints + c.joint) * 9;
      const double* j = joints.data.data() + (bf * body::kJoints + c.joint) * 3;
      const float* rj = rest.data() + 3 * c.joint;
      double a[3], b[3];
      for (int i = 0; i < 3; ++i) {
        a[i] = j[i], b[i] = j[i];
        for (int k = 0; k < 3; ++k)
          a[i] += g[3 * i + k] * (c.a[k] - rj[k]), b[i] += g[3 * i + k] * (c.b[k] - rj[k]);
      }
      // Along the axis, or beyond an end (then the end is the closest point: the direction points
      // away from the segment), at a distance well inside or well outside the radius.
      const double t = -0.3 + 1.6 * double(n) / double(N - 1);
      const bool inside = n % 3 != 2;
      const double dist =
          inside ? c.radius * rng.uniform(0.2, 0.6) : c.radius + 0.01 + rng.uniform(0.0, 0.02);
      double dir[3], e[3], ee = 0, de = 0, dd = 0;
      for (int i = 0; i < 3; ++i) dir[i] = rng.normal(), e[i] = b[i] - a[i], ee += e[i] * e[i];
      for (int i = 0; i < 3; ++i) de += dir[i] * e[i];
      const double axial = t < 0 ? -std::abs(de) : t > 1 ? std::abs(de) : 0;  // the new axial part of dir
      for (int i = 0; i < 3; ++i) dir[i] += (axial - de) / ee * e[i], dd += dir[i] * dir[i];
      const double tc = std::clamp(t, 0.0, 1.0);
      for (int i = 0; i < 3; ++i)
        pts.data[(bf * N + n) * 3 + i] = a[i] + tc * e[i] + dist * dir[i] / std::sqrt(dd);
    }
  Grad gj(joints.shape, rng), gg(grot.shape, rng), gp(pts.shape, rng);
  Buf loss({B});
  const CView<float> rj(rest.data(), {body::kJoints, 3});
  object_in_body<double>(loss.view(), gj.buf.view(), gg.buf.view(), gp.buf.view(), joints.cview(),
                         grot.cview(), rj, pts.cview(), caps, kW);
  ASSERT_GT(loss.data[0], 0);
  ASSERT_GT(loss.data[1], 0);
  const Buf dj = gj.added(), dg = gg.added(), dp = gp.added();
  auto f = [&] {
    object_in_body<double>(loss.view(), {}, {}, {}, joints.cview(), grot.cview(), rj, pts.cview(), caps, kW);
    return total(loss);
  };
  EXPECT_EQ(check_gradients(f, {{"joints", joints.view(), dj.cview()},
                                {"grot", grot.view(), dg.cview()},
                                {"points", pts.view(), dp.cview()}}),
            "");
}

// The mouth on posed heads (random joints and rotations) against places on randomly posed objects:
// frames 0, 1 and 3 are sips, frame 2 is not; the place of frame 3 is 5 mm from the mouth (within
// the slack: no gradient), the others 3-20 cm away.
TEST(GradLosses, MouthToRim) {
  nn::Rng rng(17);
  const int64_t B = 2, F = 4, J = body::kJoints;
  std::vector<float> rest(J * 3);
  for (float& x : rest) x = float(0.3 * rng.normal());
  const std::array<double, 3> mouth{0.02, 0.1, 0.05}, place{0.03, -0.02, 0.09};
  double expected[2] = {0, 0};  // the sum over sips of the distance beyond the slack
  Buf joints = randn({B, F, J, 3}, rng, 0.3), grot({B, F, J, 9}), rot({B, F, 3, 3}), trans({B, F, 3});
  const Buf r = regular_rotations(B * F * J, rng), ro = regular_rotations(B * F, rng);
  std::copy(r.data.begin(), r.data.end(), grot.data.begin());
  std::copy(ro.data.begin(), ro.data.end(), rot.data.begin());
  for (int64_t bf = 0; bf < B * F; ++bf) {
    const double* g = grot.data.data() + (bf * J + body::kHead) * 9;
    const double* j = joints.data.data() + (bf * J + body::kHead) * 3;
    const double* o = rot.data.data() + bf * 9;
    double m[3], dir[3], dd = 0;
    for (int i = 0; i < 3; ++i) {
      m[i] = j[i], dir[i] = rng.normal(), dd += dir[i] * dir[i];
      for (int k = 0; k < 3; ++k) m[i] += g[3 * i + k] * (mouth[k] - rest[body::kHead * 3 + k]);
    }
    const double dist = bf % F == 3 ? 0.005 : rng.uniform(0.03, 0.2);
    if (bf % F != 2) expected[bf / F] += std::max(0.0, dist - 0.01);
    for (int i = 0; i < 3; ++i) {  // trans puts the posed place at m + dist * dir
      double q = 0;
      for (int k = 0; k < 3; ++k) q += o[3 * i + k] * place[k];
      trans.data[bf * 3 + i] = m[i] + dist * dir[i] / std::sqrt(dd) - q;
    }
  }
  const std::vector<uint8_t> on = {1, 1, 0, 1};
  Grad gj(joints.shape, rng), gg(grot.shape, rng);
  Buf loss({B});
  const CView<float> rj(rest.data(), {J, 3});
  mouth_to_rim<double>(loss.view(), gj.buf.view(), gg.buf.view(), joints.cview(), grot.cview(), rj, mouth,
                       rot.cview(), trans.cview(), place, on, 0.01, kW);
  for (int64_t b = 0; b < B; ++b) EXPECT_NEAR(loss.data[b], expected[b] / 3, 1e-12) << "the mean over 3 sips";
  const Buf dj = gj.added(), dg = gg.added();
  for (int64_t b = 0; b < B; ++b)
    for (int64_t f : {2, 3})  // not a sip, and within the slack
      for (int i = 0; i < 3; ++i) EXPECT_EQ(dj.data[((b * F + f) * J + body::kHead) * 3 + i], 0);
  auto f = [&] {
    mouth_to_rim<double>(loss.view(), {}, {}, joints.cview(), grot.cview(), rj, mouth, rot.cview(),
                         trans.cview(), place, on, 0.01, kW);
    return total(loss);
  };
  EXPECT_EQ(check_gradients(f, {{"joints", joints.view(), dj.cview()}, {"grot", grot.view(), dg.cview()}}),
            "");
}

// The mouth's pull taken to the spine, the neck and the head only (mouth_bend_backward): against finite
// differences of the term through forward kinematics in those joints' local rotations; nothing to
// any other joint, though the term moves with the root's rotation and translation.
TEST(GradLosses, MouthBendsOnlyTheSpineNeckAndHead) {
  nn::Rng rng(23);
  const int64_t F = 3, J = body::kJoints, K = int64_t(kMouthBendJoints.size());
  std::vector<float> rest(J * 3);
  for (float& x : rest) x = float(0.2 * rng.normal());
  const CView<float> rj(rest.data(), {J, 3});
  const std::array<double, 3> mouth{0.02, 0.1, 0.05}, place{0.03, -0.02, 0.09};
  const Buf r = regular_rotations(F * J, rng), ro = regular_rotations(F, rng);
  Buf lrot({F, J, 3, 3}), trans = randn({F, 3}, rng, 0.3), to = randn({1, F, 3}, rng, 0.3);
  std::copy(r.data.begin(), r.data.end(), lrot.data.begin());
  const std::vector<uint8_t> on = {1, 0, 1};
  // The term at lrot and trans; with d, its gradient to the local rotations added to d.
  const auto term = [&](Buf* d) {
    Buf grot({F, J, 3, 3}), joints({F, J, 3}), loss({1}), dj({F, J, 3}), dg({F, J, 9});
    body::forward_kinematics<double>(grot.view(), joints.view(), lrot.cview(), trans.cview(), rj);
    mouth_to_rim<double>(loss.view(), d ? dj.view().reshape({1, F, J, 3}) : View<double>(),
                         d ? dg.view().reshape({1, F, J, 9}) : View<double>(),
                         joints.cview().reshape({1, F, J, 3}), grot.cview().reshape({1, F, J, 9}), rj, mouth,
                         ro.cview().reshape({1, F, 3, 3}), to.cview(), place, on, 0.01, kW);
    if (d) mouth_bend_backward<double>(d->view(), dj.cview(), dg.cview(), lrot.cview(), grot.cview(), rj);
    return loss.data[0];
  };
  Buf d({F, J, 3, 3});
  const double at = term(&d);
  ASSERT_GT(at, 0.05) << "the place is far from the mouth";
  const auto in_bend = [&](int64_t j) {
    return std::find(kMouthBendJoints.begin(), kMouthBendJoints.end(), int(j)) != kMouthBendJoints.end();
  };
  for (int64_t f = 0; f < F; ++f)
    for (int64_t j = 0; j < J; ++j) {
      if (in_bend(j)) continue;
      for (int i = 0; i < 9; ++i) ASSERT_EQ(d.data[(f * J + j) * 9 + i], 0) << f << " " << j;
    }
  lrot.data[0] += 0.05, trans.data[0] += 0.05;
  EXPECT_GT(std::abs(term(nullptr) - at), 1e-3) << "the root moves the mouth";
  lrot.data[0] -= 0.05, trans.data[0] -= 0.05;
  // The bending joints' rotations as one input, copied into lrot before each evaluation.
  Buf bend({F, K, 9}), expected({F, K, 9});
  for (int64_t f = 0; f < F; ++f)
    for (int64_t k = 0; k < K; ++k)
      for (int i = 0; i < 9; ++i) {
        const int64_t at_j = (f * J + kMouthBendJoints[size_t(k)]) * 9 + i;
        bend.data[(f * K + k) * 9 + i] = lrot.data[at_j], expected.data[(f * K + k) * 9 + i] = d.data[at_j];
      }
  auto f = [&] {
    for (int64_t fr = 0; fr < F; ++fr)
      for (int64_t k = 0; k < K; ++k)
        for (int i = 0; i < 9; ++i)
          lrot.data[(fr * J + kMouthBendJoints[size_t(k)]) * 9 + i] = bend.data[(fr * K + k) * 9 + i];
    return kW * term(nullptr);
  };
  EXPECT_EQ(check_gradients(f, {{"bending rotations", bend.view(), expected.cview()}}), "");
}

TEST(GradLosses, JointJitter) {
  nn::Rng rng(9);
  Buf j = randn({2, 9, body::kJoints, 3}, rng, 0.01);
  Grad g(j.shape, rng);
  Buf loss({2});
  joint_jitter<double>(loss.view(), g.buf.view(), j.cview(), 20.0, kW);
  const Buf d = g.added();
  auto f = [&] {
    joint_jitter<double>(loss.view(), {}, j.cview(), 20.0, kW);
    return total(loss);
  };
  EXPECT_EQ(check_gradients(f, {{"joints", j.view(), d.cview()}}), "");
}

TEST(GradLosses, FootSkate) {
  nn::Rng rng(10);
  const int64_t frames = 10;
  Buf j = randn({2, frames, body::kJoints, 3}, rng, 0.1);
  // Feet planted (within 1 cm of their lowest point) on most frames, lifted 10 cm on a few.
  for (int64_t b = 0; b < 2; ++b)
    for (int64_t f = 0; f < frames; ++f)
      for (int foot : {body::kLeftFoot, body::kRightFoot})
        j.data[((b * frames + f) * body::kJoints + foot) * 3 + 2] =
            (f % 4 == 3 ? 0.15 : 0.05) + rng.uniform(0.0, 0.01);
  Grad g(j.shape, rng);
  Buf loss({2});
  foot_skate<double>(loss.view(), g.buf.view(), j.cview(), kW);
  ASSERT_GT(loss.data[0], 0);
  const Buf d = g.added();
  auto f = [&] {
    foot_skate<double>(loss.view(), {}, j.cview(), kW);
    return total(loss);
  };
  EXPECT_EQ(check_gradients(f, {{"joints", j.view(), d.cview()}}), "");
}

TEST(GradLosses, FootPlant) {
  nn::Rng rng(12);
  const int64_t frames = 12;
  Buf j = randn({2, frames, body::kJoints, 3}, rng, 0.1);
  // Ankles planted (within 1 cm of their lowest point) on most frames, lifted 10 cm on a few: several
  // stretches of each ankle, gliding at random.
  for (int64_t b = 0; b < 2; ++b)
    for (int64_t f = 0; f < frames; ++f)
      for (int ankle : {body::kLeftAnkle, body::kRightAnkle})
        j.data[((b * frames + f) * body::kJoints + ankle) * 3 + 2] =
            (f % 5 == 2 ? 0.2 : 0.08) + rng.uniform(0.0, 0.01);
  Grad g(j.shape, rng);
  Buf loss({2});
  foot_plant<double>(loss.view(), g.buf.view(), j.cview(), kW);
  ASSERT_GT(loss.data[0], 0);
  const Buf d = g.added();
  auto f = [&] {
    foot_plant<double>(loss.view(), {}, j.cview(), kW);
    return total(loss);
  };
  EXPECT_EQ(check_gradients(f, {{"joints", j.view(), d.cview()}}), "");
}

TEST(GradLosses, FeetFloorContact) {
  nn::Rng rng(11);
  const int64_t frames = 8;
  Buf j = randn({2, frames, body::kJoints, 3}, rng, 0.1);
  for (int64_t i = 0; i < 2 * frames; ++i) {  // the two toes at least 1 cm apart in height
    j.data[(i * body::kJoints + body::kLeftFoot) * 3 + 2] = rng.uniform(0.0, 0.1);
    j.data[(i * body::kJoints + body::kRightFoot) * 3 + 2] =
        j.data[(i * body::kJoints + body::kLeftFoot) * 3 + 2] + (i % 2 ? 0.01 : -0.01) * rng.uniform(1, 3);
  }
  Grad g(j.shape, rng);
  Buf loss({2});
  feet_floor_contact<double>(loss.view(), g.buf.view(), j.cview(), kW);
  const Buf d = g.added();
  auto f = [&] {
    feet_floor_contact<double>(loss.view(), {}, j.cview(), kW);
    return total(loss);
  };
  EXPECT_EQ(check_gradients(f, {{"joints", j.view(), d.cview()}}), "");
}

}  // namespace
}  // namespace hoidini::test
