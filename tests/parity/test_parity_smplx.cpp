// Parity of the SMPL-X loader + forward kinematics + LBS with SMPL-X's own LBS (smplx/lbs.py, in
// numpy: tests/reference/twin_smplx.py): a random model in the real SMPL-X file layout, posed with
// random rotations of all 55 joints but the jaw and eyes, pose blend shapes included.
//
// The twin poses the model in SMPL-X's frame; the loader rotates it into the body frame by
// C = kSmplxToBody. The same motion is then root rotation R_0 C^T, local rotations C R_j C^T and
// root translation = the twin's pelvis, and must give the twin's world vertices and joints.
#include <gtest/gtest.h>

#include <cstdio>

#include "body/kinematics.h"
#include "body/skinning.h"
#include "body/smplx_loader.h"
#include "nn/arena.h"
#include "support/compare.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

// SMPL-X joint of each of our 52.
int smplx_joint(int j) {
  return j < 22 ? j : j + 3;
}

void mat3_mul(double* c, const double* a, const double* b) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      c[i * 3 + j] = 0;
      for (int k = 0; k < 3; ++k) c[i * 3 + j] += a[i * 3 + k] * b[k * 3 + j];
    }
}

template <class T>
void check(const char* what, const std::vector<T>& ours, const std::vector<double>& ref, double tol) {
  ASSERT_EQ(ours.size(), ref.size()) << what;
  const Diff d = diff(ours.data(), ref.data(), static_cast<int64_t>(ref.size()));
  EXPECT_LE(d.rel, tol) << what << ": " << d.str();
  std::printf("  %-12s %s\n", what, d.str().c_str());
}

template <class T>
void smplx_case(const std::string& dtype, double tol) {
  // Per case: ctest may run the two at once.
  const std::string dir = work_dir("smplx_parity_model_" + dtype);
  const auto f = run_twin("twin_smplx.py", {"--model-dir", dir, "--frames", "5"}, "smplx_" + dtype);
  const body::BodyModel m = body::load_smplx(
      {dir + "/model.npz", dir + "/hand_ids.json", dir + "/segmentation.json", dir + "/anchors.json"});
  const std::vector<double> rot = f.values<double>("rot"), ref_joints = f.values<double>("joints"),
                            ref_verts = f.values<double>("vertices"),
                            ref_rest = f.values<double>("rest_joints");
  const int64_t frames = f.get("rot").shape[0], nv = m.num_vertices();
  ASSERT_EQ(static_cast<int64_t>(ref_verts.size()), frames * nv * 3);

  // Rest joints: C times J_regressor . v_template, joints 0-21 and 25-54.
  double C[9], Ct[9];
  for (int k = 0; k < 9; ++k) C[k] = body::kSmplxToBody[k], Ct[k] = body::kSmplxToBody[(k % 3) * 3 + k / 3];
  std::vector<float> rest(m.rest_joints.begin(), m.rest_joints.end());
  std::vector<double> want_rest(3 * body::kJoints);
  for (int j = 0; j < body::kJoints; ++j)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) want_rest[3 * j + r] += C[r * 3 + c] * ref_rest[3 * smplx_joint(j) + c];
  check("rest_joints", rest, want_rest, 1e-6);

  // The twin's pose as our local rotations and root translation.
  std::vector<T> local(frames * body::kJoints * 9), trans(frames * 3);
  std::vector<double> want_joints(frames * body::kJoints * 3);
  for (int64_t t = 0; t < frames; ++t) {
    for (int j = 0; j < body::kJoints; ++j) {
      const double* R = &rot[(t * body::kSmplxJoints + smplx_joint(j)) * 9];
      double tmp[9], out[9];
      if (j == 0) {
        mat3_mul(out, R, Ct);
      } else {
        mat3_mul(tmp, C, R);
        mat3_mul(out, tmp, Ct);
      }
      for (int k = 0; k < 9; ++k) local[(t * body::kJoints + j) * 9 + k] = static_cast<T>(out[k]);
      for (int k = 0; k < 3; ++k)
        want_joints[(t * body::kJoints + j) * 3 + k] =
            ref_joints[(t * body::kSmplxJoints + smplx_joint(j)) * 3 + k];
    }
    for (int k = 0; k < 3; ++k) trans[t * 3 + k] = static_cast<T>(ref_joints[t * body::kSmplxJoints * 3 + k]);
  }

  std::vector<T> global(local.size()), joints(frames * body::kJoints * 3), verts(frames * nv * 3);
  const nn::Shape rot_shape{frames, body::kJoints, 3, 3}, joint_shape{frames, body::kJoints, 3};
  body::forward_kinematics<T>({global.data(), rot_shape}, {joints.data(), joint_shape},
                              {local.data(), rot_shape}, {trans.data(), nn::Shape{frames, 3}},
                              {rest.data(), nn::Shape{body::kJoints, 3}});
  const body::SkinSet set(m);
  nn::Arena arena;
  body::skin_forward<T>({verts.data(), nn::Shape{frames, nv, 3}}, {}, set, {global.data(), rot_shape},
                        {joints.data(), joint_shape}, {local.data(), rot_shape}, arena);
  check("joints", joints, want_joints, tol);
  check("vertices", verts, ref_verts, tol);
}

TEST(ParitySmplx, Float32) {
  smplx_case<float>("float32", 1e-5);
}
TEST(ParitySmplx, Float64) {
  smplx_case<double>("float64", 1e-6);
}

}  // namespace
}  // namespace hoidini::test
