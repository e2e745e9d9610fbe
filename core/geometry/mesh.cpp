#include "geometry/mesh.h"

#include <algorithm>
#include <cmath>

#include "nn/check.h"

namespace hoidini::geometry {

void Mesh::validate() const {
  HOI_CHECK(vertices.size() % 3 == 0, "mesh: vertex array of ", vertices.size(), " floats is not [V, 3]");
  HOI_CHECK(faces.size() % 3 == 0, "mesh: face array of ", faces.size(), " ids is not [F, 3]");
  for (float x : vertices) HOI_CHECK(std::isfinite(x), "mesh: non-finite vertex coordinate ", x);
  const int64_t nv = num_vertices();
  for (size_t i = 0; i < faces.size(); ++i)
    HOI_CHECK(faces[i] >= 0 && faces[i] < nv, "mesh: face ", i / 3, " refers to vertex ", faces[i], " of ",
              nv);
}

Bounds bounds(const Mesh& m) {
  HOI_CHECK(m.num_vertices() > 0, "mesh: bounds of a mesh without vertices");
  return bounds_of(m.vertices.data(), m.num_vertices());
}

Bounds bounds_of(const float* xyz, int64_t n, const uint8_t* skip) {
  Bounds b{{1, 1, 1}, {0, 0, 0}};
  bool any = false;
  for (int64_t i = 0; i < n; ++i) {
    if (skip && skip[i]) continue;
    const float* p = xyz + 3 * i;
    for (int k = 0; k < 3; ++k) {
      b.lo[k] = any ? std::min(b.lo[k], p[k]) : p[k];
      b.hi[k] = any ? std::max(b.hi[k], p[k]) : p[k];
    }
    any = true;
  }
  HOI_CHECK(any, "mesh: bounds of no point");
  return b;
}

namespace {
// e1 x e2 of face f: twice the area, along the outward normal.
Vec3d face_cross(const Mesh& m, int64_t f) {
  const int32_t* t = m.face(f);
  const Vec3d a = to_d(m.vertex(t[0]));
  return cross(to_d(m.vertex(t[1])) - a, to_d(m.vertex(t[2])) - a);
}
}  // namespace

std::vector<float> face_normals(const Mesh& m) {
  std::vector<float> n(m.faces.size());
  for (int64_t f = 0; f < m.num_faces(); ++f) {
    const Vec3d u = normalized(face_cross(m, f));
    for (int k = 0; k < 3; ++k) n[3 * f + k] = static_cast<float>(u[k]);
  }
  return n;
}

std::vector<float> vertex_normals(const Mesh& m) {
  std::vector<Vec3d> acc(m.num_vertices(), Vec3d{0, 0, 0});
  for (int64_t f = 0; f < m.num_faces(); ++f) {
    const Vec3d c = face_cross(m, f);  // |c| = 2 * area: the area weighting
    for (int k = 0; k < 3; ++k) acc[m.face(f)[k]] = acc[m.face(f)[k]] + c;
  }
  std::vector<float> n(m.vertices.size());
  for (int64_t v = 0; v < m.num_vertices(); ++v) {
    const Vec3d u = normalized(acc[v]);
    for (int k = 0; k < 3; ++k) n[3 * v + k] = static_cast<float>(u[k]);
  }
  return n;
}

std::vector<double> face_areas(const Mesh& m) {
  std::vector<double> a(m.num_faces());
  for (int64_t f = 0; f < m.num_faces(); ++f) a[f] = 0.5 * norm(face_cross(m, f));
  return a;
}

double surface_area(const Mesh& m) {
  double s = 0;
  for (double a : face_areas(m)) s += a;
  return s;
}

double signed_volume(const Mesh& m) {
  double s = 0;
  for (int64_t f = 0; f < m.num_faces(); ++f) {
    const int32_t* t = m.face(f);
    s += dot(to_d(m.vertex(t[0])), cross(to_d(m.vertex(t[1])), to_d(m.vertex(t[2]))));
  }
  return s / 6.0;
}

Vec3d vertex_mean(const Mesh& m) {
  HOI_CHECK(m.num_vertices() > 0, "mesh: mean of a mesh without vertices");
  Vec3d s{0, 0, 0};
  for (int64_t v = 0; v < m.num_vertices(); ++v) s = s + to_d(m.vertex(v));
  return (1.0 / static_cast<double>(m.num_vertices())) * s;
}

void translate(Mesh& m, const Vec3d& t) {
  for (size_t i = 0; i < m.vertices.size(); ++i) m.vertices[i] = static_cast<float>(m.vertices[i] + t[i % 3]);
}

void scale(Mesh& m, double s) {
  for (float& x : m.vertices) x = static_cast<float>(x * s);
}

Vec3d centre_at_vertex_mean(Mesh& m) {
  const Vec3d c = vertex_mean(m);
  translate(m, -1.0 * c);
  return c;
}

}  // namespace hoidini::geometry
