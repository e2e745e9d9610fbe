#include "geometry/sampling.h"

#include <algorithm>

#include "nn/check.h"

namespace hoidini::geometry {

SurfaceSamples sample_surface(const Mesh& m, int64_t n, nn::Rng& rng) {
  HOI_CHECK(n >= 0, "sample_surface: negative point count ", n);
  const std::vector<double> area = face_areas(m);
  std::vector<double> cdf(area.size());
  double total = 0;
  int64_t last = 0;  // the last face with area: where r rounding up to `total` lands
  for (size_t f = 0; f < area.size(); ++f) {
    cdf[f] = total += area[f];
    if (area[f] > 0) last = static_cast<int64_t>(f);
  }
  HOI_CHECK(total > 0, "sample_surface: the mesh has no surface area (", m.num_faces(), " faces)");
  const std::vector<float> normal = face_normals(m);

  SurfaceSamples s;
  s.points.resize(3 * n);
  s.normals.resize(3 * n);
  s.faces.resize(n);
  for (int64_t i = 0; i < n; ++i) {
    // upper_bound skips zero-area faces: their cdf step is empty.
    const double r = rng.uniform() * total;
    const int64_t f = std::min<int64_t>(std::upper_bound(cdf.begin(), cdf.end(), r) - cdf.begin(), last);
    double u = rng.uniform(), v = rng.uniform();
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const int32_t* t = m.face(f);
    const Vec3d a = to_d(m.vertex(t[0]));
    const Vec3d p = a + u * (to_d(m.vertex(t[1])) - a) + v * (to_d(m.vertex(t[2])) - a);
    for (int k = 0; k < 3; ++k) {
      s.points[3 * i + k] = static_cast<float>(p[k]);
      s.normals[3 * i + k] = normal[3 * f + k];
    }
    s.faces[i] = static_cast<int32_t>(f);
  }
  return s;
}

}  // namespace hoidini::geometry
