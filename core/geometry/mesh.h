// A triangle mesh (float vertices [V, 3], int32 faces [F, 3]) and the helpers every other geometry
// file uses. Conventions (DESIGN.md 4): metres, Z up; a closed mesh is oriented outward, i.e. faces
// are counter-clockwise seen from outside, so its signed volume is positive.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/vec.h"
#include "nn/tensor.h"

namespace hoidini::geometry {

struct Mesh {
  std::vector<float> vertices;  // [V, 3]
  std::vector<int32_t> faces;   // [F, 3], vertex ids

  int64_t num_vertices() const { return static_cast<int64_t>(vertices.size() / 3); }
  int64_t num_faces() const { return static_cast<int64_t>(faces.size() / 3); }
  nn::CView<float> vertex_view() const { return {vertices.data(), nn::Shape{num_vertices(), 3}}; }
  nn::CView<int32_t> face_view() const { return {faces.data(), nn::Shape{num_faces(), 3}}; }
  const float* vertex(int64_t v) const { return vertices.data() + 3 * v; }
  const int32_t* face(int64_t f) const { return faces.data() + 3 * f; }
  // Structure: array sizes are multiples of 3, face ids in range, coordinates finite. Throws Error.
  void validate() const;
};

struct Bounds {
  Vec3f lo{}, hi{};
  Vec3d size() const { return {double(hi[0]) - lo[0], double(hi[1]) - lo[1], double(hi[2]) - lo[2]}; }
  Vec3d center() const {
    return {0.5 * (double(hi[0]) + lo[0]), 0.5 * (double(hi[1]) + lo[1]), 0.5 * (double(hi[2]) + lo[2])};
  }
  double diagonal() const { return norm(size()); }
  // Whether p lies within the bounds, their faces included.
  bool contains(const float* p) const {
    return p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1] && p[2] >= lo[2] && p[2] <= hi[2];
  }
  bool contains(const Vec3d& p) const {
    return p[0] >= lo[0] && p[0] <= hi[0] && p[1] >= lo[1] && p[1] <= hi[1] && p[2] >= lo[2] && p[2] <= hi[2];
  }
};

// Axis-aligned bounds of the vertices; throws Error on a mesh without vertices.
Bounds bounds(const Mesh& m);
// Axis-aligned bounds of the points xyz [n, 3] but those with skip[i] (when given); throws Error
// when no point is left.
Bounds bounds_of(const float* xyz, int64_t n, const uint8_t* skip = nullptr);
// Unit face normals normalize(e1 x e2) [F, 3]; zero for a degenerate face.
std::vector<float> face_normals(const Mesh& m);
// Area-weighted vertex normals [V, 3] (the unnormalised face cross products summed, then
// normalised); zero for a vertex in no face.
std::vector<float> vertex_normals(const Mesh& m);
// Face areas [F] (double: sampling accumulates them).
std::vector<double> face_areas(const Mesh& m);
double surface_area(const Mesh& m);
// Volume by the divergence theorem: positive for a closed, outward-oriented mesh.
double signed_volume(const Mesh& m);
// Mean vertex position: the centre the object encoder uses (spec 12.6, PyG `Center`).
Vec3d vertex_mean(const Mesh& m);
void translate(Mesh& m, const Vec3d& t);
void scale(Mesh& m, double s);
// Moves the mesh so its vertex mean is the origin; returns the offset that was subtracted.
Vec3d centre_at_vertex_mean(Mesh& m);

}  // namespace hoidini::geometry
