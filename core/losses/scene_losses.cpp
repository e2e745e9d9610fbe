#include "losses/scene_losses.h"

#include <algorithm>
#include <cmath>

#include "nn/check.h"

namespace hoidini::losses {

namespace {

using geometry::Vec3d;

template <class T>
Vec3d point(const T* p) {
  return {double(p[0]), double(p[1]), double(p[2])};
}

void check_verts(const nn::Shape& s, const BodyLossVertices& layout, const char* what) {
  HOI_CHECK(s.rank == 4 && s[2] == layout.size() && s[3] == 3, what, ": vertices ", s.str(),
            " are not [B, F, ", layout.size(), ", 3] (the loss subset)");
}

}  // namespace

template <class T>
void object_above_table(View<T> loss, View<T> d_points, CView<T> points, const geometry::Table& table,
                        int64_t start_frame, T grad_scale) {
  HOI_CHECK(points.shape.rank == 4 && points.shape[3] == 3,
            "object_above_table: points must be [B, F, N, 3], got ", points.shape.str());
  const int64_t batch = points.shape[0], frames = points.shape[1], n = points.shape[2];
  check_shape(loss.shape, {batch}, "object_above_table loss");
  if (!d_points.empty()) check_shape(d_points.shape, points.shape, "object_above_table d_points");
  HOI_CHECK(start_frame >= 0, "object_above_table: negative start frame ", start_frame);
  const int64_t first = std::min(start_frame, frames);
  const double count = double(frames - first) * double(n);
  const Vec3d nrm = table.normal();
  for (int64_t b = 0; b < batch; ++b) {
    double sum = 0;
    for (int64_t f = first; f < frames; ++f)
      for (int64_t i = 0; i < n; ++i) {
        const int64_t at = ((b * frames + f) * n + i) * 3;
        const Vec3d x = point(points.data + at);
        const double d = table.signed_height(x);
        if (!(d < 0) || !table.inside_footprint(x)) continue;
        const double pen = -d, e = std::exp(pen);
        sum += pen + e - 1;
        if (d_points.empty()) continue;
        const double g = double(grad_scale) * (1 + e) / count;  // d h / d pen, and d pen / dx = -n
        for (int c = 0; c < 3; ++c) d_points.data[at + c] -= T(g * nrm[c]);
      }
    loss[b] = count > 0 ? T(sum / count) : T(0);
  }
}

template <class T>
void body_above_table(View<T> loss, View<T> d_verts, CView<T> verts, const BodyLossVertices& layout,
                      const geometry::Table& table, T grad_scale) {
  check_verts(verts.shape, layout, "body_above_table");
  const int64_t batch = verts.shape[0], frames = verts.shape[1], n = verts.shape[2];
  check_shape(loss.shape, {batch}, "body_above_table loss");
  if (!d_verts.empty()) check_shape(d_verts.shape, verts.shape, "body_above_table d_verts");
  const double count = double(frames) * double(layout.arms.size());
  const Vec3d nrm = table.normal();
  for (int64_t b = 0; b < batch; ++b) {
    double sum = 0;
    for (int64_t f = 0; f < frames; ++f)
      for (int32_t r : layout.arms) {
        const int64_t at = ((b * frames + f) * n + r) * 3;
        const Vec3d x = point(verts.data + at);
        const double d = table.signed_height(x);
        if (!(d < 0) || !table.inside_footprint(x)) continue;
        sum -= d;
        if (d_verts.empty()) continue;
        const double g = double(grad_scale) / count;
        for (int c = 0; c < 3; ++c) d_verts.data[at + c] -= T(g * nrm[c]);
      }
    loss[b] = count > 0 ? T(sum / count) : T(0);
  }
}

template <class T>
void torso_side_table(View<T> loss, View<T> d_verts, CView<T> verts, const BodyLossVertices& layout,
                      const geometry::Table& table, T grad_scale) {
  check_verts(verts.shape, layout, "torso_side_table");
  const int64_t batch = verts.shape[0], frames = verts.shape[1], n = verts.shape[2];
  check_shape(loss.shape, {batch}, "torso_side_table loss");
  if (!d_verts.empty()) check_shape(d_verts.shape, verts.shape, "torso_side_table d_verts");
  const double count = double(frames) * double(layout.torso.size());
  for (int64_t b = 0; b < batch; ++b) {
    double sum = 0;
    for (int64_t f = 0; f < frames; ++f)
      for (int32_t r : layout.torso) {
        const int64_t at = ((b * frames + f) * n + r) * 3;
        const Vec3d x = point(verts.data + at);
        if (!(std::abs(table.signed_height(x)) < kSideTableBand)) continue;
        const double e = table.edge_distance(x);
        if (!(e >= -1e-8) || !(e < kSideTableMargin))
          continue;  // outside the footprint, or clear of the edge
        const double gap = kSideTableMargin - e;
        sum += gap * gap;
        if (d_verts.empty()) continue;
        // edge_distance moves with the nearest edge's inward normal (it lies in the top plane).
        const Vec3d& m = table.edge_normal(table.nearest_edge(x));
        const double g = -2 * gap * double(grad_scale) / count;
        for (int c = 0; c < 3; ++c) d_verts.data[at + c] += T(g * m[c]);
      }
    loss[b] = count > 0 ? T(sum / count) : T(0);
  }
}

#define HOI_INSTANTIATE(T)                                                                             \
  template void object_above_table<T>(View<T>, View<T>, CView<T>, const geometry::Table&, int64_t, T); \
  template void body_above_table<T>(View<T>, View<T>, CView<T>, const BodyLossVertices&,               \
                                    const geometry::Table&, T);                                        \
  template void torso_side_table<T>(View<T>, View<T>, CView<T>, const BodyLossVertices&,               \
                                    const geometry::Table&, T);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::losses
