#include "losses/contact.h"

#include <cmath>
#include <limits>

#include "body/skeleton.h"
#include "nn/check.h"

namespace hoidini::losses {

using body::kAnchors;
using body::kAnchorsPerHand;

int64_t nearest_vertex(const double p[3], CView<float> vertices) {
  int64_t best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (int64_t v = 0; v < vertices.shape[0]; ++v) {
    const float* q = vertices.data + 3 * v;
    const double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
    const double d = dx * dx + dy * dy + dz * dz;
    if (d < best_d) best_d = d, best = v;
  }
  return best;
}

template <class T>
void contact_targets(View<T> targets, CView<T> local_points, CView<T> rot, CView<T> trans,
                     CView<float> template_vertices) {
  const BatchFrames bf = batch_frames(rot.shape, {3, 3}, "contact_targets rot");
  check_shape(trans.shape, {bf.batch, bf.frames, 3}, "contact_targets trans");
  check_shape(local_points.shape, {bf.batch, bf.frames, kAnchors, 3}, "contact_targets local_points");
  check_shape(targets.shape, {bf.batch, bf.frames, kAnchors, 3}, "contact_targets targets");
  HOI_CHECK(
      template_vertices.shape.rank == 2 && template_vertices.shape[1] == 3 && template_vertices.shape[0] > 0,
      "contact_targets: template vertices must be [V, 3], got ", template_vertices.shape.str());
  const int64_t n = bf.batch * bf.frames;
#pragma omp parallel for schedule(static)
  for (int64_t i = 0; i < n; ++i) {
    const T* r = rot.data + 9 * i;
    const T* t = trans.data + 3 * i;
    for (int a = 0; a < kAnchors; ++a) {
      const T* lp = local_points.data + 3 * (i * kAnchors + a);
      const double p[3] = {double(lp[0]), double(lp[1]), double(lp[2])};
      const float* q = template_vertices.data + 3 * nearest_vertex(p, template_vertices);
      T* o = targets.data + 3 * (i * kAnchors + a);
      for (int c = 0; c < 3; ++c)
        o[c] = r[3 * c] * T(q[0]) + r[3 * c + 1] * T(q[1]) + r[3 * c + 2] * T(q[2]) + t[c];
    }
  }
}

template <class T>
void contact_loss(View<T> loss, View<T> d_verts, CView<T> verts, const BodyLossVertices& layout,
                  CView<T> targets, CView<T> contacts, T grad_scale) {
  HOI_CHECK(verts.shape.rank == 4 && verts.shape[2] == layout.size() && verts.shape[3] == 3,
            "contact_loss: vertices ", verts.shape.str(), " are not [B, F, ", layout.size(),
            ", 3] (the loss subset)");
  const int64_t batch = verts.shape[0], frames = verts.shape[1], n = verts.shape[2];
  check_shape(targets.shape, {batch, frames, kAnchors, 3}, "contact_loss targets");
  check_shape(contacts.shape, {batch, frames, kAnchors}, "contact_loss contacts");
  check_shape(loss.shape, {batch}, "contact_loss loss");
  if (!d_verts.empty()) check_shape(d_verts.shape, verts.shape, "contact_loss d_verts");
  const double count = double(frames) * kAnchorsPerHand * 3;
  for (int64_t b = 0; b < batch; ++b) {
    double total = 0;
    for (int hand = 0; hand < 2; ++hand) {
      const auto each = [&](auto&& fn) {
        for (int64_t f = 0; f < frames; ++f)
          for (int k = 0; k < kAnchorsPerHand; ++k) {
            const int a = hand * kAnchorsPerHand + k;
            const int64_t fa = (b * frames + f) * kAnchors + a;
            if (!(contacts.data[fa] > T(kContactThreshold))) continue;  // in T, as PyTorch compares
            const int64_t at = ((b * frames + f) * n + layout.anchors[a]) * 3;
            for (int c = 0; c < 3; ++c)
              fn(at + c, double(verts.data[at + c]) - double(targets.data[3 * fa + c]));
          }
      };
      double s4 = 0;
      each([&](int64_t, double e) { s4 += e * e * e * e; });
      if (s4 == 0) continue;  // no active anchor, or all on target: value and gradient 0
      const double mean = s4 / count, value = std::pow(mean, 0.25);
      total += value;
      if (d_verts.empty()) continue;
      // d mean^(1/4) / d e = e^3 mean^(-3/4) / count
      const double g = double(grad_scale) / (count * value * value * value);
      each([&](int64_t at, double e) { d_verts.data[at] += T(g * e * e * e); });
    }
    loss[b] = T(total);
  }
}

#define HOI_INSTANTIATE(T)                                                               \
  template void contact_targets<T>(View<T>, CView<T>, CView<T>, CView<T>, CView<float>); \
  template void contact_loss<T>(View<T>, View<T>, CView<T>, const BodyLossVertices&, CView<T>, CView<T>, T);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::losses
