#include "losses/release.h"

#include <cmath>
#include <utility>

#include "body/skeleton.h"
#include "geometry/vec.h"
#include "nn/check.h"

namespace hoidini::losses {

using body::kAnchors;

template <class T>
std::vector<ReleasePoint> release_select(CView<T> verts, const BodyLossVertices& layout, CView<T> rot, CView<T> trans,
                                         const geometry::Scene& object, const std::vector<uint8_t>& mask,
                                         double clearance) {
  const BatchFrames bf = batch_frames(rot.shape, {3, 3}, "release rot");
  check_shape(trans.shape, {bf.batch, bf.frames, 3}, "release trans");
  HOI_CHECK(verts.shape.rank == 4 && verts.shape[0] == bf.batch && verts.shape[1] == bf.frames,
            "release: verts must be [B, F, n, 3] with rot's B and F");
  HOI_CHECK(int64_t(mask.size()) == bf.batch * bf.frames, "release: the mask has ", mask.size(), " entries, not B x F = ",
            bf.batch * bf.frames);
  const int64_t n = verts.shape[2];
  std::vector<ReleasePoint> out;
  for (int64_t b = 0; b < bf.batch; ++b)
    for (int64_t f = 0; f < bf.frames; ++f) {
      const uint8_t hands = mask[size_t(b * bf.frames + f)];
      if (!hands) continue;
      const T* r = rot.data + (b * bf.frames + f) * 9;
      const T* t = trans.data + (b * bf.frames + f) * 3;
      for (int a = 0; a < kAnchors; ++a) {
        if (!(hands & release_bit(a))) continue;
        const T* v = verts.data + ((b * bf.frames + f) * n + layout.anchors[a]) * 3;
        const geometry::Vec3f rest = geometry::to_f(geometry::rest_point(r, t, v));
        const float sd = object.signed_distance(rest);
        if (sd <= 0 || sd >= clearance) continue;
        const geometry::Vec3f q = object.closest_point(rest).point;
        out.push_back({b, f, a, geometry::posed_point(r, t, q.data())});
      }
    }
  return out;
}

template <class T>
void release_loss(View<T> loss, View<T> d_verts, CView<T> verts, const BodyLossVertices& layout,
                  const std::vector<ReleasePoint>& points, const std::vector<uint8_t>& mask, double clearance,
                  T grad_scale) {
  const int64_t B = loss.numel(), F = verts.shape[1], n = verts.shape[2];
  HOI_CHECK(int64_t(mask.size()) == B * F, "release: the mask has ", mask.size(), " entries, not B x F = ", B * F);
  std::vector<double> count(size_t(B), 0.0), sum(size_t(B), 0.0);
  for (int64_t b = 0; b < B; ++b)
    for (int64_t f = 0; f < F; ++f) {
      const uint8_t hands = mask[size_t(b * F + f)];
      count[size_t(b)] += ((hands & kReleaseLeft) ? body::kAnchorsPerHand : 0) + ((hands & kReleaseRight) ? body::kAnchorsPerHand : 0);
    }
  // The distance and offset of each selected anchor, once for the value and once for the gradient.
  const auto offset = [&](const ReleasePoint& p, double e[3]) {
    const int64_t at = ((p.batch * F + p.frame) * n + layout.anchors[p.anchor]) * 3;
    for (int c = 0; c < 3; ++c) e[c] = double(verts.data[at + c]) - p.surface[c];
    return std::make_pair(at, std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]));
  };
  for (const ReleasePoint& p : points) {
    double e[3];
    const double d = offset(p, e).second;
    if (d < clearance && d > 0) sum[size_t(p.batch)] += (clearance - d) * (clearance - d);
  }
  std::vector<double> value(size_t(B), 0.0);
  for (int64_t b = 0; b < B; ++b) {
    if (count[size_t(b)] > 0) value[size_t(b)] = std::sqrt(sum[size_t(b)] / count[size_t(b)]);
    loss.data[b] = T(value[size_t(b)]);
  }
  if (d_verts.empty()) return;
  for (const ReleasePoint& p : points) {
    const double v = value[size_t(p.batch)];
    double e[3];
    const auto [at, d] = offset(p, e);
    if (d >= clearance || d <= 0 || v <= 0) continue;
    const double g = double(grad_scale) * -(clearance - d) / (count[size_t(p.batch)] * v * d);
    for (int c = 0; c < 3; ++c) d_verts.data[at + c] += T(g * e[c]);
  }
}

#define HOI_INSTANTIATE(T)                                                                                        \
  template std::vector<ReleasePoint> release_select<T>(CView<T>, const BodyLossVertices&, CView<T>, CView<T>,     \
                                                       const geometry::Scene&, const std::vector<uint8_t>&, double); \
  template void release_loss<T>(View<T>, View<T>, CView<T>, const BodyLossVertices&, const std::vector<ReleasePoint>&, \
                                const std::vector<uint8_t>&, double, T);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)

}  // namespace hoidini::losses
