// Small analytic meshes for the geometry tests: an axis-aligned box and a welded icosphere, both
// closed and outward oriented.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "geometry/mesh.h"

namespace hoidini::test {

// The box [-h, h] (per axis) as 8 vertices and 12 counter-clockwise faces.
inline geometry::Mesh box_mesh(const std::array<float, 3>& h) {
  geometry::Mesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.insert(m.vertices.end(),
                      {(i & 1) ? h[0] : -h[0], (i & 2) ? h[1] : -h[1], (i & 4) ? h[2] : -h[2]});
  m.faces = {0, 2, 3, 0, 3, 1,   // z = -h
             4, 5, 7, 4, 7, 6,   // z = +h
             0, 1, 5, 0, 5, 4,   // y = -h
             2, 6, 7, 2, 7, 3,   // y = +h
             0, 4, 6, 0, 6, 2,   // x = -h
             1, 3, 7, 1, 7, 5};  // x = +h
  return m;
}

inline geometry::Mesh cube_mesh(float h) {
  return box_mesh({h, h, h});
}

// An icosahedron subdivided `levels` times (shared midpoints), on the sphere of radius r.
inline geometry::Mesh icosphere(float r, int levels) {
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<std::array<double, 3>> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                          {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                          {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<int32_t> f = {0, 11, 5,  0, 5,  1, 0, 1, 7, 0, 7,  10, 0, 10, 11, 1, 5, 9, 5, 11,
                            4, 11, 10, 2, 10, 7, 6, 7, 1, 8, 3,  9,  4, 3,  4,  2, 3, 2, 6, 3,
                            6, 8,  3,  8, 9,  4, 9, 5, 2, 4, 11, 6,  2, 10, 8,  6, 7, 9, 8, 1};
  const auto unit = [](std::array<double, 3> p) {
    const double n = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
    return std::array<double, 3>{p[0] / n, p[1] / n, p[2] / n};
  };
  for (auto& p : v) p = unit(p);
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int32_t, int32_t>, int32_t> mid;
    const auto midpoint = [&](int32_t a, int32_t b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back(unit({v[a][0] + v[b][0], v[a][1] + v[b][1], v[a][2] + v[b][2]}));
      return mid[key] = static_cast<int32_t>(v.size() - 1);
    };
    std::vector<int32_t> g;
    for (size_t i = 0; i < f.size(); i += 3) {
      const int32_t a = f[i], b = f[i + 1], c = f[i + 2];
      const int32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      g.insert(g.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
    }
    f = std::move(g);
  }
  geometry::Mesh m;
  for (const auto& p : v)
    for (double x : p) m.vertices.push_back(static_cast<float>(r * x));
  m.faces = std::move(f);
  return m;
}

}  // namespace hoidini::test
