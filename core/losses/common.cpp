#include "losses/common.h"

#include <string>

#include "nn/check.h"

namespace hoidini::losses {

BatchFrames batch_frames(const nn::Shape& s, std::initializer_list<int64_t> trailing, const char* what) {
  bool ok = s.rank == 2 + static_cast<int>(trailing.size());
  std::string want = "[B, F";
  int d = 2;
  for (int64_t t : trailing) {
    want += ", " + std::to_string(t);
    ok = ok && s.dims[d++] == t;
  }
  HOI_CHECK(ok, what, ": shape ", s.str(), ", expected ", want, "]");
  return {s.dims[0], s.dims[1]};
}

template <class T>
void pose_points(View<T> out, CView<T> rot, CView<T> trans, CView<T> rest) {
  const BatchFrames bf = batch_frames(rot.shape, {3, 3}, "pose_points rot");
  check_shape(trans.shape, {bf.batch, bf.frames, 3}, "pose_points trans");
  HOI_CHECK(rest.shape.rank == 2 && rest.shape[1] == 3, "pose_points: rest points must be [N, 3], got ",
            rest.shape.str());
  const int64_t n = rest.shape[0];
  check_shape(out.shape, {bf.batch, bf.frames, n, 3}, "pose_points out");
  for (int64_t i = 0; i < bf.batch * bf.frames; ++i) {
    const T* r = rot.data + 9 * i;
    const T* t = trans.data + 3 * i;
    T* o = out.data + 3 * n * i;
    for (int64_t p = 0; p < n; ++p) {
      const T* x = rest.data + 3 * p;
      for (int c = 0; c < 3; ++c)
        o[3 * p + c] = r[3 * c] * x[0] + r[3 * c + 1] * x[1] + r[3 * c + 2] * x[2] + t[c];
    }
  }
}

template <class T>
void pose_points_backward(View<T> d_rot, View<T> d_trans, CView<T> d_points, CView<T> rest) {
  HOI_CHECK(d_points.shape.rank == 4 && d_points.shape[3] == 3 && rest.shape.rank == 2 &&
                rest.shape[0] == d_points.shape[2] && rest.shape[1] == 3,
            "pose_points_backward: d_points ", d_points.shape.str(), " does not match rest points ",
            rest.shape.str());
  const int64_t bfn = d_points.shape[0] * d_points.shape[1], n = rest.shape[0];
  if (!d_rot.empty()) check_shape(d_rot.shape, {d_points.shape[0], d_points.shape[1], 3, 3}, "d_rot");
  if (!d_trans.empty()) check_shape(d_trans.shape, {d_points.shape[0], d_points.shape[1], 3}, "d_trans");
  for (int64_t i = 0; i < bfn; ++i) {
    T gr[9] = {}, gt[3] = {};
    const T* g = d_points.data + 3 * n * i;
    for (int64_t p = 0; p < n; ++p) {
      const T* x = rest.data + 3 * p;
      for (int c = 0; c < 3; ++c) {
        gt[c] += g[3 * p + c];
        for (int k = 0; k < 3; ++k) gr[3 * c + k] += g[3 * p + c] * x[k];
      }
    }
    if (!d_rot.empty())
      for (int k = 0; k < 9; ++k) d_rot.data[9 * i + k] += gr[k];
    if (!d_trans.empty())
      for (int k = 0; k < 3; ++k) d_trans.data[3 * i + k] += gt[k];
  }
}

#define HOI_INSTANTIATE(T)                                             \
  template void pose_points<T>(View<T>, CView<T>, CView<T>, CView<T>); \
  template void pose_points_backward<T>(View<T>, View<T>, CView<T>, CView<T>);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::losses
