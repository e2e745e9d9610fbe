// Finite-difference checks in double of every backward of core/body: the rotation conversions
// (ordinary inputs and the near-singular ones: theta -> 0 and near pi for axis-angle, nearly
// parallel 6D rows, near gimbal lock), forward kinematics, and skinning with and without pose blend
// shapes, on all vertices and on a subset. The loss is L = sum(R * y) for a random cotangent R;
// gradient buffers start as NaN, so a backward that leaves an entry unwritten fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "body/kinematics.h"
#include "body/rotations.h"
#include "body/skinning.h"
#include "support/body_fixture.h"
#include "support/buffer.h"
#include "support/gradcheck.h"

namespace hoidini::test {
namespace {

using namespace hoidini::body;
using nn::Shape;

constexpr double kPi = 3.14159265358979323846;

// Axis-angle vectors with these angles about random axes.
Buf axis_angles(const std::vector<double>& angles, nn::Rng& rng) {
  Buf b({static_cast<int64_t>(angles.size()), 3});
  for (size_t i = 0; i < angles.size(); ++i) {
    double a[3], n = 0;
    for (double& x : a) {
      x = rng.normal();
      n += x * x;
    }
    for (int c = 0; c < 3; ++c) b.data[i * 3 + c] = a[c] / std::sqrt(n) * angles[i];
  }
  return b;
}
// Rotations whose quaternion components are all at least 0.1 in magnitude: matrix -> quaternion
// has a square-root singularity wherever one of them is 0, not only at the identity.
Buf regular_axis_angles(int64_t count, nn::Rng& rng) {
  Buf b({count, 3});
  for (int64_t i = 0; i < count; ++i) {
    double q[4];
    do {
      for (double& x : q) x = rng.normal();
      const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      for (double& x : q) x = (q[0] < 0 ? -x : x) / n;
    } while (std::min({std::abs(q[0]), std::abs(q[1]), std::abs(q[2]), std::abs(q[3])}) < 0.1);
    quaternion_to_axis_angle(b.data.data() + i * 3, q);
  }
  return b;
}
Buf matrices(const Buf& aa) {
  Buf r({aa.shape[0], 3, 3});
  axis_angle_to_matrix<double>(r.view(), aa.cview());
  return r;
}

// One batched conversion y = f(x) with backward dx = b(dy, x), checked at the given inputs.
using Fwd = std::function<void(View<double>, CView<double>)>;
using Bwd = std::function<void(View<double>, CView<double>, CView<double>)>;
std::string check_conversion(Buf x, int64_t out_size, const Fwd& f, const Bwd& b, GradCheckOptions opt = {}) {
  nn::Rng rng(opt.seed + 100);
  const int64_t n = x.shape[0];
  Buf y({n, out_size}), r = randn({n, out_size}, rng), g = nan_buf(x.shape);
  b(g.view(), r.cview(), x.cview());
  auto loss = [&] {
    f(y.view(), x.cview());
    return dot(r.cview(), y.cview());
  };
  return check_gradients(loss, {{"x", x.view(), g.cview()}}, opt);
}

// The forward and backward of a batched conversion, as the two function arguments of check_conversion.
#define CONV(fn)                                             \
  [](View<double> y, CView<double> x) { fn<double>(y, x); }, \
      [](View<double> dx, CView<double> dy, CView<double> x) { fn##_backward<double>(dx, dy, x); }

// For inputs within ~1e-3 of a singularity, where the curvature is ~1e6; a larger step where the
// forward itself loses digits to cancellation (nearly parallel 6D rows).
GradCheckOptions fine_step(double step = 1e-10) {
  GradCheckOptions o;
  o.step = step;
  o.atol = 1e-5;
  o.rtol = 1e-5;
  return o;
}

// Ordinary angles, the small-angle branch (< 1e-6, and exactly 0) and near pi.
const std::vector<double> kAngles = {1.0, 2.2, 0.4, 3.0, 1e-3, 1e-5, 5e-7, 0.0, kPi - 1e-3};

TEST(GradBody, AxisAngleToQuaternion) {
  nn::Rng rng(1);
  EXPECT_EQ(check_conversion(axis_angles(kAngles, rng), 4, CONV(axis_angle_to_quaternion)), "");
}

TEST(GradBody, AxisAngleToMatrix) {
  nn::Rng rng(2);
  EXPECT_EQ(check_conversion(axis_angles(kAngles, rng), 9, CONV(axis_angle_to_matrix)), "");
}

TEST(GradBody, QuaternionToAxisAngle) {
  nn::Rng rng(3);
  // Unit quaternions of the angles above, non-unit ones, one with w < 0 (angle > pi) and w = 0.
  const Buf aa = axis_angles(kAngles, rng);
  Buf q({static_cast<int64_t>(kAngles.size()) + 3, 4});
  axis_angle_to_quaternion<double>(View<double>(q.data.data(), {aa.shape[0], 4}), aa.cview());
  const double extra[3][4] = {{1.3, 0.2, -0.4, 0.1}, {-0.3, 0.5, 0.6, -0.2}, {0.0, 0.3, -0.1, 0.9}};
  for (int i = 0; i < 3; ++i)
    for (int c = 0; c < 4; ++c) q.data[(aa.shape[0] + i) * 4 + c] = extra[i][c];
  EXPECT_EQ(check_conversion(q, 3, CONV(quaternion_to_axis_angle)), "");
}

TEST(GradBody, QuaternionToMatrix) {
  nn::Rng rng(4);
  Buf q = randn({8, 4}, rng);  // not unit: the 2/|q|^2 scaling is differentiated too
  EXPECT_EQ(check_conversion(q, 9, CONV(quaternion_to_matrix)), "");
}

TEST(GradBody, MatrixToQuaternionAndAxisAngle) {
  nn::Rng rng(5);
  const Buf general = matrices(regular_axis_angles(6, rng));
  EXPECT_EQ(check_conversion(general, 4, CONV(matrix_to_quaternion)), "");
  EXPECT_EQ(check_conversion(general, 3, CONV(matrix_to_axis_angle)), "");
  // Near the identity (x, y, z -> 0) and near pi (w -> 0) the square roots are steep.
  const Buf singular = matrices(axis_angles({1e-2, 3e-3, kPi - 1e-2, kPi - 3e-3}, rng));
  EXPECT_EQ(check_conversion(singular, 4, CONV(matrix_to_quaternion), fine_step()), "");
  EXPECT_EQ(check_conversion(singular, 3, CONV(matrix_to_axis_angle), fine_step()), "");
}

TEST(GradBody, SixD) {
  nn::Rng rng(6);
  const Buf general = randn({6, 6}, rng);
  EXPECT_EQ(check_conversion(general, 9, CONV(rotation_6d_to_matrix)), "");
  // Nearly parallel rows (gap 1e-3 and 1e-5 of the row length) and a short first row.
  Buf near({3, 6});
  const double gaps[3] = {1e-3, 1e-5, 0.3};
  for (int i = 0; i < 3; ++i) {
    double a[3];
    for (double& x : a) x = rng.normal();
    for (int c = 0; c < 3; ++c) {
      near.data[i * 6 + c] = i == 2 ? 1e-3 * a[c] : a[c];
      near.data[i * 6 + 3 + c] = -1.7 * a[c] + gaps[i] * rng.normal();
    }
  }
  EXPECT_EQ(check_conversion(near, 9, CONV(rotation_6d_to_matrix), fine_step(1e-8)), "");
  Buf r = randn({4, 9}, rng);
  EXPECT_EQ(check_conversion(
                r, 6, [](View<double> d6, CView<double> m) { matrix_to_rotation_6d<double>(d6, m); },
                [](View<double> dr, CView<double> dd6, CView<double>) {
                  matrix_to_rotation_6d_backward<double>(dr, dd6);
                }),
            "");
}

TEST(GradBody, Euler) {
  nn::Rng rng(7);
  for (EulerOrder order : {EulerOrder::ZYX, EulerOrder::XYZ}) {
    const char* name = order == EulerOrder::ZYX ? "ZYX" : "XYZ";
    Buf e = randn({6, 3}, rng, 1.2);
    EXPECT_EQ(check_conversion(
                  e, 9, [&](View<double> r, CView<double> x) { euler_to_matrix<double>(r, x, order); },
                  [&](View<double> dx, CView<double> dr, CView<double> x) {
                    euler_to_matrix_backward<double>(dx, dr, x, order);
                  }),
              "")
        << name;
    auto fwd = [&](View<double> y, CView<double> r) { matrix_to_euler<double>(y, r, order); };
    auto bwd = [&](View<double> dr, CView<double> dy, CView<double> r) {
      matrix_to_euler_backward<double>(dr, dy, r, order);
    };
    // Middle angles away from +-pi/2, then within 1e-3 of gimbal lock.
    Buf angles({5, 3});
    const double mid[5] = {0.3, -1.2, 1.0, kPi / 2 - 1e-3, -kPi / 2 + 1e-3};
    for (int i = 0; i < 5; ++i) {
      angles.data[i * 3] = rng.uniform(-3, 3);
      angles.data[i * 3 + 1] = mid[i];
      angles.data[i * 3 + 2] = rng.uniform(-3, 3);
    }
    Buf r({5, 9});
    euler_to_matrix<double>(r.view(), angles.cview(), order);
    Buf general({3, 9}), lock({2, 9});
    std::copy(r.data.begin(), r.data.begin() + 27, general.data.begin());
    std::copy(r.data.begin() + 27, r.data.end(), lock.data.begin());
    EXPECT_EQ(check_conversion(general, 3, fwd, bwd), "") << name;
    EXPECT_EQ(check_conversion(lock, 3, fwd, bwd, fine_step()), "") << name << " near gimbal lock";
  }
}

TEST(GradBody, RotationZ) {
  nn::Rng rng(8);
  EXPECT_EQ(check_conversion(randn({5, 1}, rng, 2.0), 9, CONV(rotation_z)), "");
}

// ---- forward kinematics and skinning ----

// Random rotations plus noise: FK and LBS are polynomials in the matrix entries, so the entries are
// checked as independent inputs.
Buf random_rotations(int64_t count, nn::Rng& rng, double noise = 0.05) {
  std::vector<double> angles(static_cast<size_t>(count));
  for (double& a : angles) a = rng.uniform(0.1, 2.5);
  Buf r = matrices(axis_angles(angles, rng));
  for (double& x : r.data) x += noise * rng.normal();
  return r;
}

struct FkCase {
  int64_t nf;
  body::BodyModel model;
  Buf local, trans;
  FkCase(int64_t f, nn::Rng& rng, bool pose_dirs = false, int64_t vertices = 30)
      : nf(f),
        model(random_body_model(vertices, pose_dirs, 11)),
        local(random_rotations(f * kJoints, rng)),
        trans(randn({f, 3}, rng)) {
    local.shape = {f, kJoints, 3, 3};
  }
  CView<float> rest() const { return {model.rest_joints.data(), {kJoints, 3}}; }
  void fk(Buf& global, Buf& joints) const {
    forward_kinematics<double>(global.view(), joints.view(), local.cview(), trans.cview(), rest());
  }
};

void fk_case(bool use_global, bool use_joints) {
  nn::Rng rng(20);
  FkCase c(3, rng);
  Buf global({c.nf, kJoints, 3, 3}), joints({c.nf, kJoints, 3});
  Buf rg = randn(global.shape, rng), rj = randn(joints.shape, rng);
  Buf dl = nan_buf(c.local.shape), dt = nan_buf(c.trans.shape);
  c.fk(global, joints);
  forward_kinematics_backward<double>(dl.view(), dt.view(), use_global ? rg.cview() : CView<double>(),
                                      use_joints ? rj.cview() : CView<double>(), c.local.cview(),
                                      global.cview(), c.rest());
  auto loss = [&] {
    c.fk(global, joints);
    return (use_global ? dot(rg.cview(), global.cview()) : 0.0) +
           (use_joints ? dot(rj.cview(), joints.cview()) : 0.0);
  };
  EXPECT_EQ(
      check_gradients(loss, {{"local", c.local.view(), dl.cview()}, {"trans", c.trans.view(), dt.cview()}}),
      "");
}
TEST(GradBody, ForwardKinematics) {
  fk_case(true, true);
}
TEST(GradBody, ForwardKinematicsJointsOnly) {
  fk_case(false, true);
}
TEST(GradBody, ForwardKinematicsRotationsOnly) {
  fk_case(true, false);
}

// Skinning alone: global rotations, joints and (with pose blend shapes) local rotations as inputs.
void skin_case(bool blend, std::vector<int32_t> ids) {
  nn::Rng rng(30);
  const int64_t nf = 2;
  const body::BodyModel model = random_body_model(40, true, 12);
  const SkinSet set(model, std::move(ids));
  const int64_t n = set.size();
  Buf global = random_rotations(nf * kJoints, rng), joints = randn({nf, kJoints, 3}, rng, 0.5),
      local = random_rotations(nf * kJoints, rng);
  global.shape = local.shape = {nf, kJoints, 3, 3};
  Buf verts({nf, n, 3}), r = randn(verts.shape, rng);
  Buf dg = nan_buf(global.shape), dj = nan_buf(joints.shape), dl = nan_buf(local.shape);
  nn::Arena arena(1 << 20);
  const CView<double> lv = blend ? local.cview() : CView<double>();
  skin_backward<double>(dg.view(), dj.view(), dl.view(), r.cview(), set, global.cview(), lv, {}, arena);
  auto loss = [&] {
    skin_forward<double>(verts.view(), {}, set, global.cview(), joints.cview(), lv, arena);
    return dot(r.cview(), verts.cview());
  };
  std::vector<GradInput> inputs = {{"global", global.view(), dg.cview()},
                                   {"joints", joints.view(), dj.cview()}};
  if (blend) inputs.push_back({"local", local.view(), dl.cview()});
  EXPECT_EQ(check_gradients(loss, inputs), "");
  if (!blend) {
    for (double x : dl.data) EXPECT_EQ(x, 0.0);
  }
}
TEST(GradBody, Skinning) {
  skin_case(false, {});
}
TEST(GradBody, SkinningPoseBlendShapes) {
  skin_case(true, {});
}
TEST(GradBody, SkinningPoseBlendShapesSubset) {
  skin_case(true, {17, 3, 4, 5, 39, 0, 22});
}

// The composition later users run: local rotations and root translation -> FK -> skinning, the
// skinning's local-rotation gradient added to FK's (accumulate), a loss on vertices and joints.
TEST(GradBody, KinematicsAndSkinningChain) {
  nn::Rng rng(40);
  FkCase c(2, rng, true, 40);
  const SkinSet set(c.model, {1, 2, 3, 10, 30, 31});
  const int64_t n = set.size();
  Buf global({c.nf, kJoints, 3, 3}), joints({c.nf, kJoints, 3}), verts({c.nf, n, 3}), vposed({c.nf, n, 3});
  Buf rv = randn(verts.shape, rng), rj = randn(joints.shape, rng);
  nn::Arena arena(1 << 20);
  auto forward = [&] {
    c.fk(global, joints);
    skin_forward<double>(verts.view(), vposed.view(), set, global.cview(), joints.cview(), c.local.cview(),
                         arena);
  };
  forward();
  Buf dg = nan_buf(global.shape), dj = nan_buf(joints.shape), dl = nan_buf(c.local.shape),
      dt = nan_buf(c.trans.shape);
  skin_backward<double>(dg.view(), dj.view(), dl.view(), rv.cview(), set, global.cview(), c.local.cview(),
                        vposed.cview(), arena);
  for (size_t i = 0; i < dj.data.size(); ++i) dj.data[i] += rj.data[i];
  forward_kinematics_backward<double>(dl.view(), dt.view(), dg.cview(), dj.cview(), c.local.cview(),
                                      global.cview(), c.rest(), true);
  auto loss = [&] {
    forward();
    return dot(rv.cview(), verts.cview()) + dot(rj.cview(), joints.cview());
  };
  EXPECT_EQ(
      check_gradients(loss, {{"local", c.local.view(), dl.cview()}, {"trans", c.trans.view(), dt.cview()}}),
      "");
}

// Axis-angle pose -> local rotations and back.
TEST(GradBody, PoseConversions) {
  nn::Rng rng(50);
  Buf pose = regular_axis_angles(2 * kJoints, rng);
  pose.shape = {2, kJoints * 3};
  EXPECT_EQ(check_conversion(pose, 9 * kJoints, CONV(pose_to_local_rotations)), "");
  Buf local({2, kJoints * 9});
  pose_to_local_rotations<double>(local.view(), pose.cview());
  EXPECT_EQ(check_conversion(local, 3 * kJoints, CONV(local_rotations_to_pose)), "");
}

}  // namespace
}  // namespace hoidini::test
