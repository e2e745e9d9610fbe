// Rotation conversions, forward kinematics and skinning: known values, round trips, the rest pose,
// and the properties later users rely on (orthonormal 6D decode, w >= 0, determinism, shape checks).
#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "body/kinematics.h"
#include "body/rotations.h"
#include "body/skinning.h"
#include "nn/rng.h"
#include "support/body_fixture.h"
#include "support/errors.h"

namespace hoidini::test {
namespace {

using namespace hoidini::body;

constexpr double kPi = 3.14159265358979323846;

void expect_near_all(const double* a, const double* b, int n, double tol, const char* what) {
  for (int i = 0; i < n; ++i) EXPECT_NEAR(a[i], b[i], tol) << what << " [" << i << "]";
}

void random_axis_angle(double* aa, nn::Rng& rng, double max_angle) {
  double axis[3], n = 0;
  for (double& x : axis) {
    x = rng.normal();
    n += x * x;
  }
  const double angle = rng.uniform(0.01, max_angle);
  for (int i = 0; i < 3; ++i) aa[i] = axis[i] / std::sqrt(n) * angle;
}

TEST(Rotations, QuarterTurnsAboutEachAxis) {
  const double h = std::sqrt(0.5);
  // Column-vector convention: a quarter turn about x takes y to z.
  const double rx[9] = {1, 0, 0, 0, 0, -1, 0, 1, 0};
  const double ry[9] = {0, 0, 1, 0, 1, 0, -1, 0, 0};
  const double rz[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  const double* want[3] = {rx, ry, rz};
  for (int axis = 0; axis < 3; ++axis) {
    double aa[3] = {0, 0, 0}, r[9], q[4], back[3], e[3];
    aa[axis] = kPi / 2;
    axis_angle_to_matrix(r, aa);
    expect_near_all(r, want[axis], 9, 1e-12, "matrix");
    axis_angle_to_quaternion(q, aa);
    const double qw[4] = {h, axis == 0 ? h : 0, axis == 1 ? h : 0, axis == 2 ? h : 0};
    expect_near_all(q, qw, 4, 1e-12, "quaternion");
    matrix_to_axis_angle(back, r);
    expect_near_all(back, aa, 3, 1e-12, "axis-angle");
    // Euler ZYX returns (z, y, x).
    matrix_to_euler(e, r, EulerOrder::ZYX);
    const double ez[3] = {axis == 2 ? kPi / 2 : 0, axis == 1 ? kPi / 2 : 0, axis == 0 ? kPi / 2 : 0};
    expect_near_all(e, ez, 3, 1e-7, "euler ZYX");  // y = pi/2 is gimbal lock: asin is flat there
  }
  double r[9];
  rotation_z(r, kPi / 2);
  expect_near_all(r, rz, 9, 1e-12, "rotation_z");
}

TEST(Rotations, RoundTrips) {
  nn::Rng rng(3);
  for (int t = 0; t < 200; ++t) {
    double aa[3], r[9], back[3], q[4], r2[9], d6[6], e[3];
    random_axis_angle(aa, rng, kPi - 0.01);
    axis_angle_to_matrix(r, aa);
    matrix_to_axis_angle(back, r);
    expect_near_all(back, aa, 3, 1e-9, "axis-angle -> matrix -> axis-angle");
    matrix_to_quaternion(q, r);
    EXPECT_GE(q[0], 0.0);
    quaternion_to_axis_angle(back, q);
    expect_near_all(back, aa, 3, 1e-9, "matrix -> quaternion -> axis-angle");
    matrix_to_rotation_6d(d6, r);
    rotation_6d_to_matrix(r2, d6);
    expect_near_all(r2, r, 9, 1e-12, "matrix -> 6D -> matrix");
    for (EulerOrder order : {EulerOrder::ZYX, EulerOrder::XYZ}) {
      matrix_to_euler(e, r, order);
      euler_to_matrix(r2, e, order);
      expect_near_all(r2, r, 9, 1e-9, "matrix -> euler -> matrix");
    }
    const double eul[3] = {rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)};
    for (EulerOrder order : {EulerOrder::ZYX, EulerOrder::XYZ}) {
      euler_to_matrix(r2, eul, order);
      matrix_to_euler(e, r2, order);
      expect_near_all(e, eul, 3, 1e-9, "euler -> matrix -> euler");
    }
  }
}

TEST(Rotations, EulerZyxComposesRzRyRx) {
  const double e[3] = {0.7, -0.4, 1.9};
  double rz[9], ry[9], rx[9], t[9], want[9], got[9];
  const double az[3] = {0, 0, e[0]}, ay[3] = {0, e[1], 0}, ax[3] = {e[2], 0, 0};
  axis_angle_to_matrix(rz, az);
  axis_angle_to_matrix(ry, ay);
  axis_angle_to_matrix(rx, ax);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      t[i * 3 + j] = rz[i * 3] * ry[j] + rz[i * 3 + 1] * ry[3 + j] + rz[i * 3 + 2] * ry[6 + j];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      want[i * 3 + j] = t[i * 3] * rx[j] + t[i * 3 + 1] * rx[3 + j] + t[i * 3 + 2] * rx[6 + j];
  euler_to_matrix(got, e, EulerOrder::ZYX);
  expect_near_all(got, want, 9, 1e-12, "Rz Ry Rx");
  rotation_z(got, e[0]);
  expect_near_all(got, rz, 9, 1e-12, "rotation_z vs axis-angle about z");
}

TEST(Rotations, SmallAnglesAndIdentity) {
  for (double theta : {0.0, 1e-9, 5e-7, 2e-6, 1e-3}) {
    const double aa[3] = {theta * 0.6, -theta * 0.8, 0};
    double q[4], back[3], r[9];
    axis_angle_to_quaternion(q, aa);
    EXPECT_NEAR(q[0], std::cos(theta / 2), 1e-15);
    EXPECT_NEAR(q[1], aa[0] * 0.5, 1e-6 * theta);
    quaternion_to_axis_angle(back, q);
    expect_near_all(back, aa, 3, 1e-15, "small-angle quaternion round trip");
    axis_angle_to_matrix(r, aa);
    EXPECT_NEAR(r[7], aa[0], 1e-6);  // R = I + [aa]x to first order
  }
  const double eye[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  double aa[3];
  matrix_to_axis_angle(aa, eye);
  for (double x : aa) EXPECT_EQ(x, 0.0);
}

TEST(Rotations, SixDDecodeIsOrthonormal) {
  nn::Rng rng(5);
  for (int t = 0; t < 100; ++t) {
    double d6[6], r[9];
    for (double& x : d6) x = rng.normal();
    // Nearly parallel rows: one Gram-Schmidt pass (the reference's) keeps orthogonality to ~eps/|gap|.
    const bool parallel = t % 10 == 0;
    if (parallel)
      for (int i = 0; i < 3; ++i) d6[3 + i] = 2.5 * d6[i] + 1e-7 * rng.normal();
    const double tol = parallel ? 1e-6 : 1e-12;
    rotation_6d_to_matrix(r, d6);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const double dot = r[i * 3] * r[j * 3] + r[i * 3 + 1] * r[j * 3 + 1] + r[i * 3 + 2] * r[j * 3 + 2];
        EXPECT_NEAR(dot, i == j ? 1.0 : 0.0, tol) << "rows " << i << ", " << j;
      }
    const double det = r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
                       r[2] * (r[3] * r[7] - r[4] * r[6]);
    EXPECT_NEAR(det, 1.0, tol);
    // The first row is the normalised first 3 values.
    const double n = std::sqrt(d6[0] * d6[0] + d6[1] * d6[1] + d6[2] * d6[2]);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(r[i], d6[i] / n, 1e-12);
  }
  const double zero[6] = {0, 0, 0, 0, 0, 0};
  double r[9];
  rotation_6d_to_matrix(r, zero);
  for (double x : r) EXPECT_TRUE(std::isfinite(x));  // the epsilon keeps a degenerate input finite
}

TEST(Rotations, BatchedMatchesPerElementAndChecksSizes) {
  nn::Rng rng(9);
  std::vector<float> aa(5000 * 3), r(5000 * 9), back(5000 * 3);
  for (float& x : aa) x = static_cast<float>(rng.normal());
  axis_angle_to_matrix<float>(View<float>(r.data(), {5000, 9}), CView<float>(aa.data(), {5000, 3}));
  float one[9];
  for (int i : {0, 1234, 4999}) {
    axis_angle_to_matrix(one, aa.data() + i * 3);
    EXPECT_EQ(std::memcmp(one, r.data() + i * 9, sizeof one), 0) << "element " << i;
  }
  matrix_to_axis_angle<float>(View<float>(back.data(), {5000, 3}), CView<float>(r.data(), {5000, 3, 3}));
  const std::string msg = error_of([&] {
    axis_angle_to_matrix<float>(View<float>(r.data(), {4999, 9}), CView<float>(aa.data(), {5000, 3}));
  });
  EXPECT_TRUE(contains(msg, "axis_angle_to_matrix")) << msg;
}

// ---- forward kinematics and skinning ----

struct Pose {
  int64_t nf;
  std::vector<double> local, trans, global, joints;
  explicit Pose(int64_t f)
      : nf(f), local(f * kJoints * 9), trans(f * 3), global(f * kJoints * 9), joints(f * kJoints * 3) {}
  CView<double> local_v() const { return {local.data(), {nf, kJoints, 3, 3}}; }
  void fk(const BodyModel& m) {
    forward_kinematics<double>(
        View<double>(global.data(), {nf, kJoints, 3, 3}), View<double>(joints.data(), {nf, kJoints, 3}),
        local_v(), CView<double>(trans.data(), {nf, 3}), CView<float>(m.rest_joints.data(), {kJoints, 3}));
  }
};

Pose rest_pose(const BodyModel& m, int64_t nf) {
  Pose p(nf);
  for (int64_t i = 0; i < nf * kJoints; ++i)
    for (int d = 0; d < 3; ++d) p.local[i * 9 + d * 4] = 1;
  for (int64_t f = 0; f < nf; ++f)
    for (int c = 0; c < 3; ++c) p.trans[f * 3 + c] = m.rest_joints[c];
  return p;
}

Pose random_pose(const BodyModel& m, int64_t nf, nn::Rng& rng) {
  Pose p(nf);
  std::vector<double> aa(nf * kJoints * 3);
  for (double& x : aa) x = 0.5 * rng.normal();
  pose_to_local_rotations<double>(View<double>(p.local.data(), {nf, kJoints, 3, 3}),
                                  CView<double>(aa.data(), {nf, kJoints * 3}));
  for (double& x : p.trans) x = rng.normal();
  p.fk(m);
  return p;
}

TEST(Kinematics, RestPoseGivesRestJoints) {
  const BodyModel m = random_body_model(10, false, 1);
  Pose p = rest_pose(m, 3);
  p.fk(m);
  for (int64_t f = 0; f < 3; ++f)
    for (int i = 0; i < kJoints * 3; ++i) EXPECT_NEAR(p.joints[f * kJoints * 3 + i], m.rest_joints[i], 1e-6);
  for (int64_t i = 0; i < 3 * kJoints; ++i)
    for (int e = 0; e < 9; ++e) EXPECT_EQ(p.global[i * 9 + e], (e % 4 == 0) ? 1.0 : 0.0);
}

TEST(Kinematics, RootTranslationIsThePelvisAndRotatingTheRootIsRigid) {
  const BodyModel m = random_body_model(10, false, 2);
  Pose p = rest_pose(m, 1);
  const double aa[3] = {0.3, -1.1, 0.4};
  double r[9];
  axis_angle_to_matrix(r, aa);
  for (int e = 0; e < 9; ++e) p.local[e] = r[e];
  const double t[3] = {1.5, -0.2, 0.9};
  for (int c = 0; c < 3; ++c) p.trans[c] = t[c];
  p.fk(m);
  for (int j = 0; j < kJoints; ++j) {
    const double off[3] = {m.rest_joints[j * 3] - m.rest_joints[0],
                           m.rest_joints[j * 3 + 1] - m.rest_joints[1],
                           m.rest_joints[j * 3 + 2] - m.rest_joints[2]};
    for (int c = 0; c < 3; ++c) {
      const double want = t[c] + r[c * 3] * off[0] + r[c * 3 + 1] * off[1] + r[c * 3 + 2] * off[2];
      EXPECT_NEAR(p.joints[j * 3 + c], want, 1e-6) << "joint " << j;
    }
  }
}

TEST(Kinematics, PoseRoundTrip) {
  nn::Rng rng(4);
  std::vector<double> pose(2 * 156), local(2 * 52 * 9), back(2 * 156);
  for (double& x : pose) x = 0.7 * rng.normal();
  pose_to_local_rotations<double>(View<double>(local.data(), {2, 52, 3, 3}),
                                  CView<double>(pose.data(), {2, 156}));
  local_rotations_to_pose<double>(View<double>(back.data(), {2, 52, 3}),
                                  CView<double>(local.data(), {2, 52, 3, 3}));
  expect_near_all(back.data(), pose.data(), 2 * 156, 1e-9, "pose round trip");
  const std::string msg = error_of([&] {
    pose_to_local_rotations<double>(View<double>(local.data(), {2, 52, 3, 3}),
                                    CView<double>(pose.data(), {2, 150}));
  });
  EXPECT_TRUE(contains(msg, "[F, 156]")) << msg;
}

std::vector<double> skin(const SkinSet& set, const Pose& p, bool blend) {
  nn::Arena arena(1 << 20);
  std::vector<double> v(p.nf * set.size() * 3);
  skin_forward<double>(View<double>(v.data(), {p.nf, set.size(), 3}), {}, set,
                       CView<double>(p.global.data(), {p.nf, kJoints, 3, 3}),
                       CView<double>(p.joints.data(), {p.nf, kJoints, 3}),
                       blend ? p.local_v() : CView<double>(), arena);
  return v;
}

TEST(Skinning, RestPoseGivesRestVertices) {
  const BodyModel m = random_body_model(50, true, 3);
  Pose p = rest_pose(m, 2);
  p.fk(m);
  const SkinSet all(m);
  for (bool blend : {false, true}) {
    const std::vector<double> v = skin(all, p, blend);
    for (int64_t f = 0; f < 2; ++f)
      for (int64_t i = 0; i < 50 * 3; ++i) EXPECT_NEAR(v[f * 150 + i], m.rest_vertices[i], 1e-6);
  }
}

TEST(Skinning, SubsetIsTheSameVertices) {
  const BodyModel m = random_body_model(300, true, 4);
  nn::Rng rng(5);
  const Pose p = random_pose(m, 3, rng);
  const std::vector<int32_t> ids = {7, 3, 200, 201, 202, 299, 0};
  const std::vector<double> full = skin(SkinSet(m), p, true), sub = skin(SkinSet(m, ids), p, true);
  for (int64_t f = 0; f < 3; ++f)
    for (size_t k = 0; k < ids.size(); ++k)
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(sub[(f * ids.size() + k) * 3 + c], full[(f * 300 + ids[k]) * 3 + c], 1e-12);
  const std::string msg = error_of([&] { SkinSet(m, {300}); });
  EXPECT_TRUE(contains(msg, "out of range")) << msg;
}

TEST(Skinning, RigidWhenEveryVertexFollowsOneJoint) {
  BodyModel m = random_body_model(20, false, 6);
  m.skin_offsets.clear();
  m.skin_joints.clear();
  m.skin_weights.clear();
  for (int v = 0; v <= 20; ++v) m.skin_offsets.push_back(v);
  for (int v = 0; v < 20; ++v) {
    m.skin_joints.push_back(kLeftWrist);
    m.skin_weights.push_back(1.f);
  }
  nn::Rng rng(7);
  const Pose p = random_pose(m, 1, rng);
  const std::vector<double> v = skin(SkinSet(m), p, false);
  const double* g = p.global.data() + kLeftWrist * 9;
  const double* jw = p.joints.data() + kLeftWrist * 3;
  for (int i = 0; i < 20; ++i) {
    double x[3];
    for (int c = 0; c < 3; ++c)
      x[c] = double(m.rest_vertices[i * 3 + c]) - double(m.rest_joints[kLeftWrist * 3 + c]);
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(v[i * 3 + c], jw[c] + g[c * 3] * x[0] + g[c * 3 + 1] * x[1] + g[c * 3 + 2] * x[2], 1e-9);
  }
}

// The backward's sums do not depend on the thread count, and the kept v_posed gives the same result
// as recomputing it.
TEST(Skinning, BackwardIsDeterministicAcrossThreadCounts) {
  const BodyModel m = random_body_model(700, true, 8);
  nn::Rng rng(9);
  const int64_t nf = 5;
  std::vector<float> local(nf * kJoints * 9), global(local.size()), joints(nf * kJoints * 3), trans(nf * 3);
  {
    const Pose p = random_pose(m, nf, rng);
    std::copy(p.local.begin(), p.local.end(), local.begin());
    std::copy(p.global.begin(), p.global.end(), global.begin());
    std::copy(p.joints.begin(), p.joints.end(), joints.begin());
  }
  const SkinSet set(m);
  const int64_t n = set.size();
  std::vector<float> dv(nf * n * 3), v(dv.size()), vp(dv.size());
  for (float& x : dv) x = static_cast<float>(rng.normal());
  const CView<float> gv(global.data(), {nf, kJoints, 3, 3}), jv(joints.data(), {nf, kJoints, 3}),
      lv(local.data(), {nf, kJoints, 3, 3});
  nn::Arena arena(1 << 20);
  skin_forward<float>(View<float>(v.data(), {nf, n, 3}), View<float>(vp.data(), {nf, n, 3}), set, gv, jv, lv,
                      arena);
  auto run = [&](int threads, bool keep) {
    std::vector<float> out(nf * kJoints * 15);
    float* dg = out.data();
    float* dj = dg + nf * kJoints * 9;
    std::vector<float> dl(nf * kJoints * 9);
    omp_set_num_threads(threads);
    skin_backward<float>(View<float>(dg, {nf, kJoints, 3, 3}), View<float>(dj, {nf, kJoints, 3}),
                         View<float>(dl.data(), {nf, kJoints, 3, 3}), CView<float>(dv.data(), {nf, n, 3}),
                         set, gv, lv, keep ? CView<float>(vp.data(), {nf, n, 3}) : CView<float>(), arena);
    out.insert(out.end(), dl.begin(), dl.end());
    return out;
  };
  const int saved = omp_get_max_threads();
  const std::vector<float> a = run(1, true), b = run(2, true), c = run(2, false);
  omp_set_num_threads(saved);
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0);
  EXPECT_EQ(std::memcmp(a.data(), c.data(), a.size() * sizeof(float)), 0);
  EXPECT_EQ(arena.bytes_in_use(), 0u);
}

TEST(Skinning, PoseBlendShapesNeedPoseDirs) {
  const BodyModel m = random_body_model(10, false, 10);
  Pose p = rest_pose(m, 1);
  p.fk(m);
  const std::string msg = error_of([&] { skin(SkinSet(m), p, true); });
  EXPECT_TRUE(contains(msg, "no pose blend shapes")) << msg;
}

}  // namespace
}  // namespace hoidini::test
