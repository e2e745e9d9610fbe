#include "losses/mouth.h"

#include <cmath>

#include "body/kinematics.h"
#include "body/skeleton.h"
#include "nn/check.h"

namespace hoidini::losses {

template <class T>
void mouth_to_rim(View<T> loss, View<T> d_joints, View<T> d_grot, CView<T> joints, CView<T> grot,
                  CView<float> rest_joints, const std::array<double, 3>& mouth_rest, CView<T> rot,
                  CView<T> trans, const std::array<double, 3>& place, const std::vector<uint8_t>& on,
                  double slack, T grad_scale) {
  using body::kHead;
  using body::kJoints;
  const BatchFrames bf = batch_frames(joints.shape, {kJoints, 3}, "mouth_to_rim joints");
  const int64_t B = bf.batch, F = bf.frames;
  check_shape(grot.shape, {B, F, kJoints, 9}, "mouth_to_rim rotations");
  check_shape(rest_joints.shape, {kJoints, 3}, "mouth_to_rim rest joints");
  check_shape(rot.shape, {B, F, 3, 3}, "mouth_to_rim object rotations");
  check_shape(trans.shape, {B, F, 3}, "mouth_to_rim object translations");
  check_shape(loss.shape, {B}, "mouth_to_rim loss");
  HOI_CHECK(static_cast<int64_t>(on.size()) == F, "mouth_to_rim: ", on.size(), " frame marks for ", F,
            " frames");
  if (!d_joints.empty()) check_shape(d_joints.shape, joints.shape, "mouth_to_rim d_joints");
  if (!d_grot.empty()) check_shape(d_grot.shape, grot.shape, "mouth_to_rim d_grot");
  int64_t n = 0;
  for (uint8_t o : on) n += o != 0;
  for (int64_t b = 0; b < B; ++b) loss.data[b] = T(0);
  if (n == 0) return;
  const float* rest = rest_joints.data + kHead * 3;
  for (int64_t b = 0; b < B; ++b) {
    double sum = 0;
    for (int64_t f = 0; f < F; ++f) {
      if (!on[size_t(f)]) continue;
      const int64_t bf_ = b * F + f;
      const std::array<double, 3> m =
          body::pose_on_bone(mouth_rest, joints.data + (bf_ * kJoints + kHead) * 3,
                             grot.data + (bf_ * kJoints + kHead) * 9, rest);
      const T* r = rot.data + bf_ * 9;
      const T* t = trans.data + bf_ * 3;
      std::array<double, 3> e;  // m_f - p_f
      double norm2 = 0;
      for (int i = 0; i < 3; ++i) {
        double q = double(t[i]);
        for (int k = 0; k < 3; ++k) q += double(r[3 * i + k]) * place[k];
        e[i] = m[i] - q, norm2 += e[i] * e[i];
      }
      const double d = std::sqrt(norm2);
      if (!(d > slack)) continue;
      sum += d - slack;
      // d(d - slack)/dm = e / d.
      const double s = double(grad_scale) / (double(n) * d);
      body::pose_on_bone_backward({s * e[0], s * e[1], s * e[2]}, mouth_rest, rest,
                                  d_joints.empty() ? nullptr : d_joints.data + (bf_ * kJoints + kHead) * 3,
                                  d_grot.empty() ? nullptr : d_grot.data + (bf_ * kJoints + kHead) * 9);
    }
    loss.data[b] = T(sum / double(n));
  }
}

template <class T>
void mouth_bend_backward(View<T> d_local_rot, CView<T> d_joints, CView<T> d_grot, CView<T> local_rot,
                         CView<T> global_rot, CView<float> rest_joints) {
  const int64_t F = local_rot.shape.rank > 0 ? local_rot.shape[0] : 0, J = body::kJoints;
  check_shape(local_rot.shape, {F, J, 3, 3}, "mouth_bend_backward local rotations");
  check_shape(d_local_rot.shape, {F, J, 3, 3}, "mouth_bend_backward d_local_rot");
  std::vector<T> d_all(size_t(F * J * 9));
  body::forward_kinematics_backward<T>(View<T>(d_all.data(), {F, J, 3, 3}), {}, d_grot, d_joints, local_rot,
                                       global_rot, rest_joints);
  for (int64_t f = 0; f < F; ++f)
    for (int j : kMouthBendJoints)
      for (int i = 0; i < 9; ++i) d_local_rot.data[(f * J + j) * 9 + i] += d_all[size_t((f * J + j) * 9 + i)];
}

template void mouth_to_rim<float>(View<float>, View<float>, View<float>, CView<float>, CView<float>,
                                  CView<float>, const std::array<double, 3>&, CView<float>, CView<float>,
                                  const std::array<double, 3>&, const std::vector<uint8_t>&, double, float);
template void mouth_to_rim<double>(View<double>, View<double>, View<double>, CView<double>, CView<double>,
                                   CView<float>, const std::array<double, 3>&, CView<double>, CView<double>,
                                   const std::array<double, 3>&, const std::vector<uint8_t>&, double, double);
template void mouth_bend_backward<float>(View<float>, CView<float>, CView<float>, CView<float>, CView<float>,
                                         CView<float>);
template void mouth_bend_backward<double>(View<double>, CView<double>, CView<double>, CView<double>,
                                          CView<double>, CView<float>);

}  // namespace hoidini::losses
