#include "losses/mouth.h"

#include <cmath>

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
  double local[3];  // the mouth from the head joint, rest frame
  for (int i = 0; i < 3; ++i) local[i] = mouth_rest[i] - double(rest_joints[kHead * 3 + i]);
  for (int64_t b = 0; b < B; ++b) {
    double sum = 0;
    for (int64_t f = 0; f < F; ++f) {
      if (!on[size_t(f)]) continue;
      const int64_t bf_ = b * F + f;
      const T* j = joints.data + (bf_ * kJoints + kHead) * 3;
      const T* g = grot.data + (bf_ * kJoints + kHead) * 9;
      const T* r = rot.data + bf_ * 9;
      const T* t = trans.data + bf_ * 3;
      double e[3], norm2 = 0;  // m_f - p_f
      for (int i = 0; i < 3; ++i) {
        double m = double(j[i]), q = double(t[i]);
        for (int k = 0; k < 3; ++k)
          m += double(g[3 * i + k]) * local[k], q += double(r[3 * i + k]) * place[k];
        e[i] = m - q, norm2 += e[i] * e[i];
      }
      const double d = std::sqrt(norm2);
      if (!(d > slack)) continue;
      sum += d - slack;
      // d(d - slack)/dm = e / d; dm/dJ = I, dm/dG_ik = local_k.
      const double s = double(grad_scale) / (double(n) * d);
      for (int i = 0; i < 3; ++i) {
        if (!d_joints.empty()) d_joints.data[(bf_ * kJoints + kHead) * 3 + i] += T(s * e[i]);
        if (!d_grot.empty())
          for (int k = 0; k < 3; ++k)
            d_grot.data[(bf_ * kJoints + kHead) * 9 + 3 * i + k] += T(s * e[i] * local[k]);
      }
    }
    loss.data[b] = T(sum / double(n));
  }
}

template void mouth_to_rim<float>(View<float>, View<float>, View<float>, CView<float>, CView<float>,
                                  CView<float>, const std::array<double, 3>&, CView<float>, CView<float>,
                                  const std::array<double, 3>&, const std::vector<uint8_t>&, double, float);
template void mouth_to_rim<double>(View<double>, View<double>, View<double>, CView<double>, CView<double>,
                                   CView<float>, const std::array<double, 3>&, CView<double>, CView<double>,
                                   const std::array<double, 3>&, const std::vector<uint8_t>&, double, double);

}  // namespace hoidini::losses
