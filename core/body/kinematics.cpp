#include "body/kinematics.h"

#include <array>

#include "body/mat3.h"
#include "body/rotations.h"
#include "body/skeleton.h"

namespace hoidini::body {

namespace {

constexpr int64_t kParallelFrames = 8;  // FK costs ~2k flops per frame: thread only longer sequences

int64_t frame_count(CView<float> rest_joints, const nn::Shape& local_rot) {
  HOI_CHECK(rest_joints.numel() == kJoints * 3, "forward kinematics: rest joints ", rest_joints.shape.str(),
            ", expected [52, 3]");
  const int64_t per_frame = kJoints * 9;
  HOI_CHECK(local_rot.numel() % per_frame == 0, "forward kinematics: local rotations ", local_rot.str(),
            ", expected [F, 52, 3, 3]");
  return local_rot.numel() / per_frame;
}

void check_count(int64_t got, int64_t want, const nn::Shape& s, const char* what) {
  HOI_CHECK(got == want, "forward kinematics: ", what, " ", s.str(), " holds ", got, " values, expected ",
            want);
}

}  // namespace

template <class T>
void forward_kinematics(View<T> global_rot, View<T> joints, CView<T> local_rot, CView<T> root_trans,
                        CView<float> rest_joints) {
  const int64_t nf = frame_count(rest_joints, local_rot.shape);
  check_count(root_trans.numel(), nf * 3, root_trans.shape, "root translation");
  check_count(global_rot.numel(), nf * kJoints * 9, global_rot.shape, "global rotations");
  check_count(joints.numel(), nf * kJoints * 3, joints.shape, "joints");
  const float* rj = rest_joints.data;
#pragma omp parallel for schedule(static) if (nf >= kParallelFrames)
  for (int64_t f = 0; f < nf; ++f) {
    const T* l = local_rot.data + f * kJoints * 9;
    T* g = global_rot.data + f * kJoints * 9;
    T* p = joints.data + f * kJoints * 3;
    for (int i = 0; i < 9; ++i) g[i] = l[i];
    for (int i = 0; i < 3; ++i) p[i] = root_trans.data[f * 3 + i];
    for (int j = 1; j < kJoints; ++j) {
      const int par = kParents[j];
      mat3_mul(g + j * 9, g + par * 9, l + j * 9);
      const T off[3] = {T(rj[j * 3] - rj[par * 3]), T(rj[j * 3 + 1] - rj[par * 3 + 1]),
                        T(rj[j * 3 + 2] - rj[par * 3 + 2])};
      mat3_vec(p + j * 3, g + par * 9, off);
      for (int i = 0; i < 3; ++i) p[j * 3 + i] += p[par * 3 + i];
    }
  }
}

template <class T>
void forward_kinematics_backward(View<T> d_local_rot, View<T> d_root_trans, CView<T> d_global_rot,
                                 CView<T> d_joints, CView<T> local_rot, CView<T> global_rot,
                                 CView<float> rest_joints, bool accumulate) {
  const int64_t nf = frame_count(rest_joints, local_rot.shape);
  check_count(global_rot.numel(), nf * kJoints * 9, global_rot.shape, "global rotations");
  check_count(d_local_rot.numel(), nf * kJoints * 9, d_local_rot.shape, "local rotation gradient");
  if (!d_global_rot.empty())
    check_count(d_global_rot.numel(), nf * kJoints * 9, d_global_rot.shape, "global rotation gradient");
  if (!d_joints.empty()) check_count(d_joints.numel(), nf * kJoints * 3, d_joints.shape, "joint gradient");
  if (!d_root_trans.empty())
    check_count(d_root_trans.numel(), nf * 3, d_root_trans.shape, "root translation gradient");
  const float* rj = rest_joints.data;
#pragma omp parallel for schedule(static) if (nf >= kParallelFrames)
  for (int64_t f = 0; f < nf; ++f) {
    const T* l = local_rot.data + f * kJoints * 9;
    const T* g = global_rot.data + f * kJoints * 9;
    T* dl = d_local_rot.data + f * kJoints * 9;
    // Gradients of every joint's G and p, children's contributions added before a parent is visited
    // (parents precede children, so a reverse sweep suffices).
    std::array<T, kJoints * 9> dg;
    std::array<T, kJoints * 3> dp;
    if (d_global_rot.empty())
      dg.fill(T(0));
    else
      for (int i = 0; i < kJoints * 9; ++i) dg[i] = d_global_rot.data[f * kJoints * 9 + i];
    if (d_joints.empty())
      dp.fill(T(0));
    else
      for (int i = 0; i < kJoints * 3; ++i) dp[i] = d_joints.data[f * kJoints * 3 + i];
    T t[9];
    for (int j = kJoints - 1; j >= 1; --j) {
      const int par = kParents[j];
      const T off[3] = {T(rj[j * 3] - rj[par * 3]), T(rj[j * 3 + 1] - rj[par * 3 + 1]),
                        T(rj[j * 3 + 2] - rj[par * 3 + 2])};
      const T* dpj = dp.data() + j * 3;
      T* dgp = dg.data() + par * 9;
      for (int a = 0; a < 3; ++a) {
        dp[par * 3 + a] += dpj[a];
        for (int b = 0; b < 3; ++b) dgp[a * 3 + b] += dpj[a] * off[b];
      }
      // G_j = G_p L_j
      mat3_mul_atb(t, g + par * 9, dg.data() + j * 9);
      for (int i = 0; i < 9; ++i) dl[j * 9 + i] = accumulate ? dl[j * 9 + i] + t[i] : t[i];
      mat3_mul_abt(t, dg.data() + j * 9, l + j * 9);
      for (int i = 0; i < 9; ++i) dgp[i] += t[i];
    }
    for (int i = 0; i < 9; ++i) dl[i] = accumulate ? dl[i] + dg[i] : dg[i];
    if (!d_root_trans.empty())
      for (int i = 0; i < 3; ++i) d_root_trans.data[f * 3 + i] = dp[i];
  }
}

namespace {
void check_pose(const nn::Shape& pose, const nn::Shape& local_rot, const char* what) {
  HOI_CHECK(pose.numel() % (kJoints * 3) == 0 && local_rot.numel() == pose.numel() * 3, what, ": pose ",
            pose.str(), " and local rotations ", local_rot.str(), " are not [F, 156] and [F, 52, 3, 3]");
}
}  // namespace

template <class T>
void pose_to_local_rotations(View<T> local_rot, CView<T> pose) {
  check_pose(pose.shape, local_rot.shape, "pose_to_local_rotations");
  axis_angle_to_matrix<T>(local_rot, pose);
}
template <class T>
void pose_to_local_rotations_backward(View<T> d_pose, CView<T> d_local_rot, CView<T> pose) {
  check_pose(pose.shape, d_local_rot.shape, "pose_to_local_rotations_backward");
  axis_angle_to_matrix_backward<T>(d_pose, d_local_rot, pose);
}
template <class T>
void local_rotations_to_pose(View<T> pose, CView<T> local_rot) {
  check_pose(pose.shape, local_rot.shape, "local_rotations_to_pose");
  matrix_to_axis_angle<T>(pose, local_rot);
}
template <class T>
void local_rotations_to_pose_backward(View<T> d_local_rot, CView<T> d_pose, CView<T> local_rot) {
  check_pose(d_pose.shape, local_rot.shape, "local_rotations_to_pose_backward");
  matrix_to_axis_angle_backward<T>(d_local_rot, d_pose, local_rot);
}

#define HOI_INSTANTIATE(T)                                                                               \
  template void forward_kinematics<T>(View<T>, View<T>, CView<T>, CView<T>, CView<float>);               \
  template void forward_kinematics_backward<T>(View<T>, View<T>, CView<T>, CView<T>, CView<T>, CView<T>, \
                                               CView<float>, bool);                                      \
  template void pose_to_local_rotations<T>(View<T>, CView<T>);                                           \
  template void pose_to_local_rotations_backward<T>(View<T>, CView<T>, CView<T>);                        \
  template void local_rotations_to_pose<T>(View<T>, CView<T>);                                           \
  template void local_rotations_to_pose_backward<T>(View<T>, CView<T>, CView<T>);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::body
