// Mesh helpers, clean-up, topology, surface sampling, simplification (meshoptimizer), the
// manifold decimator and the isosurface extractor, against analytic answers.
#include <gtest/gtest.h>

#include "support/errors.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "geometry/clean.h"
#include "geometry/decimate.h"
#include "geometry/isosurface.h"
#include "geometry/mesh.h"
#include "geometry/sampling.h"
#include "geometry/simplify.h"
#include "geometry/topology.h"
#include "nn/rng.h"
#include "support/meshes.h"

namespace hoidini::test {
namespace {

using geometry::Mesh;
using geometry::Vec3d;
using namespace geometry;  // the Vec3d operators: std::array operands, so ADL cannot find them

int64_t euler(const Mesh& m) {
  return m.num_vertices() - geometry::check_edges(m).edges + m.num_faces();
}

// The same surface with a vertex per face corner, as STL stores it.
Mesh soup(const Mesh& m) {
  Mesh s;
  for (int64_t f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      s.vertices.insert(s.vertices.end(), m.vertex(m.face(f)[k]), m.vertex(m.face(f)[k]) + 3);
      s.faces.push_back(static_cast<int32_t>(3 * f + k));
    }
  return s;
}

TEST(GeometryMesh, BoxHelpers) {
  Mesh m = box_mesh({0.1f, 0.2f, 0.3f});
  m.validate();
  const geometry::Bounds b = geometry::bounds(m);
  EXPECT_FLOAT_EQ(b.lo[1], -0.2f);
  EXPECT_FLOAT_EQ(b.hi[2], 0.3f);
  EXPECT_NEAR(b.diagonal(), std::sqrt(0.04 + 0.16 + 0.36) * 1.0, 1e-6);
  const float inside[3] = {0.1f, 0, -0.3f}, outside[3] = {0, 0.21f, 0};
  EXPECT_TRUE(b.contains(inside));  // faces included
  EXPECT_FALSE(b.contains(outside));
  EXPECT_TRUE(b.contains(Vec3d{0, -0.2, 0}));
  EXPECT_FALSE(b.contains(Vec3d{0, 0, 0.31}));
  // Bounds of points but the skipped ones: the first point and the third only.
  const float pts[9] = {-1, 0, 2, 5, 5, 5, 1, -2, 0};
  const uint8_t skip[3] = {0, 1, 0};
  const geometry::Bounds s = geometry::bounds_of(pts, 3, skip);
  EXPECT_FLOAT_EQ(s.lo[0], -1);
  EXPECT_FLOAT_EQ(s.hi[0], 1);
  EXPECT_FLOAT_EQ(s.lo[1], -2);
  EXPECT_FLOAT_EQ(s.hi[2], 2);
  EXPECT_FLOAT_EQ(geometry::bounds_of(pts, 3).hi[1], 5);
  const uint8_t all[3] = {1, 1, 1};
  EXPECT_TRUE(contains(error_of([&] { geometry::bounds_of(pts, 3, all); }), "no point"));
  EXPECT_NEAR(geometry::surface_area(m), 2 * (0.2 * 0.4 + 0.2 * 0.6 + 0.4 * 0.6), 1e-6);
  EXPECT_NEAR(geometry::signed_volume(m), 0.2 * 0.4 * 0.6, 1e-7);
  const std::vector<float> fn = geometry::face_normals(m);
  EXPECT_FLOAT_EQ(fn[2], -1.0f);      // face 0 lies on z = -h
  EXPECT_FLOAT_EQ(fn[3 * 11], 1.0f);  // face 11 on x = +h
  // Corners 0 and 7 lie on the split diagonal of all three of their faces, so they are in both
  // triangles of each: the area-weighted normal is proportional to the x, y, z face areas 0.24,
  // 0.12, 0.08, pointing out.
  const std::vector<float> vn = geometry::vertex_normals(m);
  for (int v : {0, 7}) {
    const float* p = m.vertex(v);
    const double len = std::sqrt(0.24 * 0.24 + 0.12 * 0.12 + 0.08 * 0.08);
    EXPECT_NEAR(vn[3 * v], std::copysign(0.24 / len, p[0]), 1e-6) << v;
    EXPECT_NEAR(vn[3 * v + 1], std::copysign(0.12 / len, p[1]), 1e-6) << v;
    EXPECT_NEAR(vn[3 * v + 2], std::copysign(0.08 / len, p[2]), 1e-6) << v;
  }

  geometry::translate(m, {1, 2, 3});
  const Vec3d c = geometry::centre_at_vertex_mean(m);
  EXPECT_NEAR(c[0], 1, 1e-6);
  EXPECT_NEAR(c[2], 3, 1e-6);
  EXPECT_NEAR(geometry::vertex_mean(m)[1], 0, 1e-6);
  geometry::scale(m, 2);
  EXPECT_NEAR(geometry::signed_volume(m), 8 * 0.2 * 0.4 * 0.6, 1e-6);
}

TEST(GeometryMesh, ValidateRejectsBadMeshes) {
  Mesh m = cube_mesh(0.1f);
  m.faces[5] = 8;
  EXPECT_TRUE(contains(error_of([&] { m.validate(); }), "refers to vertex 8"));
  m = cube_mesh(0.1f);
  m.vertices[4] = std::nanf("");
  EXPECT_TRUE(contains(error_of([&] { m.validate(); }), "non-finite"));
  m = cube_mesh(0.1f);
  m.faces.pop_back();
  EXPECT_TRUE(contains(error_of([&] { m.validate(); }), "not [F, 3]"));
  EXPECT_TRUE(contains(error_of([] { geometry::bounds(Mesh{}); }), "without vertices"));
}

TEST(GeometryMesh, CleanWeldsAndDropsDegenerates) {
  Mesh s = soup(cube_mesh(0.1f));
  ASSERT_EQ(s.num_vertices(), 36);
  // A face with a repeated vertex, and an unused vertex.
  s.vertices.insert(s.vertices.end(), {1, 2, 3});
  s.faces.insert(s.faces.end(), {0, 0, 1});
  const geometry::CleanReport r = geometry::clean(s);
  EXPECT_EQ(s.num_vertices(), 8);
  EXPECT_EQ(s.num_faces(), 12);
  EXPECT_EQ(r.merged_vertices, 28);
  EXPECT_EQ(r.dropped_faces, 1);
  EXPECT_EQ(r.dropped_vertices, 1);
  EXPECT_TRUE(geometry::check_edges(s).watertight());
  EXPECT_NEAR(geometry::signed_volume(s), 0.008, 1e-8);
}

TEST(GeometryMesh, CleanKeepsZeroAreaFacesThatCloseTheSurface) {
  // Tetrahedron a b c d with face (a b d) split at the midpoint m of edge ab. Face (a c b) still
  // runs along ab directly, so the collinear sliver (a b m) is what closes the surface: dropping
  // it for its zero area would leave three boundary edges.
  Mesh t;
  t.vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0.5f, 0, 0};  // a b c d m
  t.faces = {0, 2, 1, 0, 4, 3, 4, 1, 3, 1, 2, 3, 0, 3, 2, 0, 1, 4};
  ASSERT_TRUE(geometry::check_edges(t).watertight());
  const geometry::CleanReport r = geometry::clean(t);
  EXPECT_EQ(r.dropped_faces, 0);
  EXPECT_EQ(t.num_faces(), 6);
  EXPECT_TRUE(geometry::check_edges(t).watertight());
  EXPECT_NEAR(geometry::signed_volume(t), 1.0 / 6, 1e-7);
}

TEST(GeometryTopology, CubeIsWatertight) {
  const geometry::EdgeReport r = geometry::check_edges(cube_mesh(0.1f));
  EXPECT_TRUE(r.watertight()) << r.str();
  EXPECT_EQ(r.edges, 18);
  EXPECT_EQ(euler(cube_mesh(0.1f)), 2);
}

TEST(GeometryTopology, FindsHolesFlipsAndFins) {
  Mesh open = cube_mesh(0.1f);
  open.faces.resize(33);  // the last face gone
  geometry::EdgeReport r = geometry::check_edges(open);
  EXPECT_FALSE(r.watertight());
  EXPECT_EQ(r.boundary_edges, 3);
  EXPECT_EQ(r.non_manifold_edges + r.misoriented_edges, 0);

  Mesh flipped = cube_mesh(0.1f);
  std::swap(flipped.faces[1], flipped.faces[2]);
  r = geometry::check_edges(flipped);
  EXPECT_EQ(r.misoriented_edges, 3);
  EXPECT_EQ(r.boundary_edges, 0);

  Mesh fin = cube_mesh(0.1f);
  fin.faces.insert(fin.faces.end(), {0, 2, 3});  // a second copy of face 0
  r = geometry::check_edges(fin);
  EXPECT_EQ(r.non_manifold_edges, 3);

  Mesh degenerate = cube_mesh(0.1f);
  degenerate.faces.insert(degenerate.faces.end(), {0, 0, 3});
  r = geometry::check_edges(degenerate);
  EXPECT_EQ(r.degenerate_faces, 1);
  EXPECT_FALSE(r.watertight());
}

TEST(GeometrySampling, DeterministicForASeed) {
  const Mesh m = icosphere(0.05f, 2);
  nn::Rng a(7), b(7), c(8);
  const auto sa = geometry::sample_surface(m, 512, a), sb = geometry::sample_surface(m, 512, b),
             sc = geometry::sample_surface(m, 512, c);
  EXPECT_EQ(sa.points, sb.points);
  EXPECT_EQ(sa.normals, sb.normals);
  EXPECT_EQ(sa.faces, sb.faces);
  EXPECT_NE(sa.points, sc.points);
  EXPECT_EQ(sa.points.size(), 3u * 512);
}

TEST(GeometrySampling, PointsLieOnTheirFacesWithTheirNormals) {
  const Mesh m = icosphere(0.05f, 1);
  nn::Rng rng(3);
  const auto s = geometry::sample_surface(m, 4000, rng);
  const std::vector<float> fn = geometry::face_normals(m);
  double mean_b1 = 0, mean_b2 = 0;
  for (int i = 0; i < 4000; ++i) {
    const int32_t* t = m.face(s.faces[i]);
    const Vec3d a = geometry::to_d(m.vertex(t[0])), e1 = geometry::to_d(m.vertex(t[1])) - a,
                e2 = geometry::to_d(m.vertex(t[2])) - a, p = geometry::to_d(&s.points[3 * i]) - a;
    // Solve p = b1 e1 + b2 e2 in the face plane.
    const double d11 = dot(e1, e1), d12 = dot(e1, e2), d22 = dot(e2, e2), p1 = dot(p, e1), p2 = dot(p, e2);
    const double det = d11 * d22 - d12 * d12;
    const double b1 = (p1 * d22 - p2 * d12) / det, b2 = (p2 * d11 - p1 * d12) / det;
    ASSERT_GE(b1, -1e-5);
    ASSERT_GE(b2, -1e-5);
    ASSERT_LE(b1 + b2, 1 + 1e-5);  // the u + v > 1 fold keeps every point inside
    const Vec3d n = geometry::to_d(&fn[3 * s.faces[i]]);
    ASSERT_NEAR(std::abs(dot(p - (b1 * e1 + b2 * e2), n)), 0, 1e-7);
    for (int k = 0; k < 3; ++k) ASSERT_EQ(s.normals[3 * i + k], fn[3 * s.faces[i] + k]);
    mean_b1 += b1 / 4000;
    mean_b2 += b2 / 4000;
  }
  // Uniform on a triangle: each barycentric weight has mean 1/3 (sd 0.24, so 4 sigma is 0.015).
  EXPECT_NEAR(mean_b1, 1.0 / 3, 0.015);
  EXPECT_NEAR(mean_b2, 1.0 / 3, 0.015);
}

TEST(GeometrySampling, FacesAreChosenByArea) {
  // Box faces of areas 0.06, 0.03 and 0.02 (x, y and z pairs): the share of each pair follows area.
  const Mesh m = box_mesh({0.05f, 0.1f, 0.15f});
  nn::Rng rng(11);
  const int n = 20000;
  const auto s = geometry::sample_surface(m, n, rng);
  int on_z = 0, on_y = 0, on_x = 0;
  for (int i = 0; i < n; ++i) {
    const float* p = &s.points[3 * i];
    if (std::abs(std::abs(p[2]) - 0.15f) < 1e-6f)
      ++on_z;
    else if (std::abs(std::abs(p[1]) - 0.1f) < 1e-6f)
      ++on_y;
    else if (std::abs(std::abs(p[0]) - 0.05f) < 1e-6f)
      ++on_x;
  }
  EXPECT_EQ(on_x + on_y + on_z, n);
  const double total = 0.02 + 0.03 + 0.06;
  // 4 binomial sigmas.
  const auto near = [&](int count, double area) {
    const double p = area / total;
    return std::abs(count - n * p) < 4 * std::sqrt(n * p * (1 - p));
  };
  EXPECT_TRUE(near(on_x, 0.06)) << on_x;
  EXPECT_TRUE(near(on_y, 0.03)) << on_y;
  EXPECT_TRUE(near(on_z, 0.02)) << on_z;
}

TEST(GeometrySampling, ZeroAreaFacesAreNeverChosen) {
  Mesh m = cube_mesh(0.1f);
  m.vertices.insert(m.vertices.end(), {1, 1, 1});
  m.faces.insert(m.faces.end(), {8, 8, 8});  // appended last: where a rounding-up draw would land
  nn::Rng rng(5);
  const auto s = geometry::sample_surface(m, 5000, rng);
  for (int32_t f : s.faces) ASSERT_LT(f, 12);
  nn::Rng r2(1);
  EXPECT_TRUE(contains(error_of([&] { geometry::sample_surface(Mesh{}, 4, r2); }), "no surface area"));
}

TEST(GeometrySimplify, ReachesTheTargetOnAWeldedSphere) {
  const Mesh m = icosphere(0.05f, 4);  // 5120 faces
  const geometry::SimplifyResult r = geometry::simplify(m, 1000);
  EXPECT_EQ(r.faces_before, 5120);
  EXPECT_LE(r.faces_after, 1000);
  EXPECT_GE(r.faces_after, 900);
  EXPECT_EQ(r.faces_after, r.mesh.num_faces());
  EXPECT_NEAR(geometry::signed_volume(r.mesh), geometry::signed_volume(m), 0.03 * geometry::signed_volume(m));
  EXPECT_GT(r.absolute_error, 0);
  EXPECT_LT(r.absolute_error, 0.005);
}

TEST(GeometrySimplify, WeldsASoupFirst) {
  // Without welding every triangle is an island and no edge can collapse.
  const geometry::SimplifyResult r = geometry::simplify(soup(icosphere(0.05f, 3)), 300);
  EXPECT_EQ(r.faces_before, 1280);
  EXPECT_LE(r.faces_after, 300);
  EXPECT_GE(r.faces_after, 250);
}

// The icosphere without its cap z > 0.03: an open mesh with a circular boundary.
Mesh open_sphere() {
  Mesh m = icosphere(0.05f, 3);
  std::vector<int32_t> kept;
  for (int64_t f = 0; f < m.num_faces(); ++f) {
    bool cap = true;
    for (int k = 0; k < 3; ++k) cap = cap && m.vertex(m.face(f)[k])[2] > 0.03f;
    if (!cap) kept.insert(kept.end(), m.face(f), m.face(f) + 3);
  }
  m.faces = kept;
  geometry::clean(m);
  return m;
}

// The positions of the vertices on boundary edges, sorted.
std::vector<std::array<float, 3>> boundary_positions(const Mesh& m) {
  std::map<std::pair<int32_t, int32_t>, int> uses;
  for (int64_t f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) ++uses[std::minmax(m.face(f)[k], m.face(f)[(k + 1) % 3])];
  std::vector<std::array<float, 3>> out;
  for (const auto& [e, n] : uses)
    if (n == 1)
      for (int32_t v : {e.first, e.second}) out.push_back({m.vertex(v)[0], m.vertex(v)[1], m.vertex(v)[2]});
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

TEST(GeometrySimplify, OptionsLockTheBorderAndBoundTheError) {
  const Mesh open = open_sphere();
  geometry::SimplifyOptions lock;
  lock.lock_border = true;
  const geometry::SimplifyResult locked = geometry::simplify(open, 200, lock);
  EXPECT_EQ(boundary_positions(locked.mesh), boundary_positions(open));
  EXPECT_NE(boundary_positions(geometry::simplify(open, 200).mesh), boundary_positions(open));

  geometry::SimplifyOptions tight;
  tight.max_relative_error = 1e-4f;
  const geometry::SimplifyResult r = geometry::simplify(icosphere(0.05f, 4), 100, tight);
  EXPECT_GT(r.faces_after, 1000);  // the error bound stops it long before the target
  EXPECT_LE(r.relative_error, 1e-4f);
}

TEST(GeometrySimplify, TargetAboveTheCountKeepsTheMesh) {
  const Mesh m = icosphere(0.05f, 2);
  const geometry::SimplifyResult r = geometry::simplify(m, 10000);
  EXPECT_EQ(r.faces_after, 320);
  Mesh welded = m;
  geometry::clean(welded);
  EXPECT_EQ(r.mesh.faces, welded.faces);
  EXPECT_EQ(r.mesh.vertices, welded.vertices);
  EXPECT_TRUE(contains(error_of([&] { geometry::simplify(m, 0); }), "< 1"));
}

// A torus of ring radius R and tube radius r around z, through the origin.
double torus_field(const Vec3d& p) {
  const double q = std::sqrt(p[0] * p[0] + p[1] * p[1]) - 0.04;
  return std::sqrt(q * q + p[2] * p[2]) - 0.012;
}

TEST(GeometryIsosurface, SphereIsClosedAndAccurate) {
  const auto field = [](const Vec3d& p) { return std::sqrt(dot(p, p)) - 0.05; };
  const geometry::Grid g = geometry::grid_around({-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05}, 0.004);
  for (bool bound : {false, true}) {
    const Mesh m = geometry::extract_isosurface(field, g, bound);
    const geometry::EdgeReport e = geometry::check_edges(m);
    EXPECT_TRUE(e.watertight()) << e.str();
    EXPECT_EQ(euler(m), 2);
    EXPECT_NEAR(geometry::signed_volume(m), 4.0 / 3 * M_PI * 0.05 * 0.05 * 0.05, 0.01 * 5.24e-4);
    for (int64_t v = 0; v < m.num_vertices(); ++v)
      ASSERT_NEAR(geometry::norm(geometry::to_d(m.vertex(v))), 0.05, 0.004 * 0.1);
    Mesh c = m;
    EXPECT_EQ(geometry::clean(c).merged_vertices, 0);  // no two crossings coincide
  }
  // Skipping blocks far from the surface changes nothing.
  EXPECT_EQ(geometry::extract_isosurface(field, g, false).vertices,
            geometry::extract_isosurface(field, g, true).vertices);
}

TEST(GeometryIsosurface, TorusHasGenusOne) {
  const Mesh m = geometry::extract_isosurface(
      torus_field, geometry::grid_around({-0.052, -0.052, -0.012}, {0.052, 0.052, 0.012}, 0.003), true);
  EXPECT_TRUE(geometry::check_edges(m).watertight());
  EXPECT_EQ(euler(m), 0);
  EXPECT_NEAR(geometry::signed_volume(m), 2 * M_PI * M_PI * 0.04 * 0.012 * 0.012, 0.02 * 1.137e-4);
}

TEST(GeometryIsosurface, FieldMustBePositiveOnTheBoundary) {
  const auto field = [](const Vec3d& p) { return std::sqrt(dot(p, p)) - 0.05; };
  EXPECT_TRUE(contains(error_of([&] {
                         geometry::extract_isosurface(
                             field, geometry::grid_around({-0.03, -0.03, -0.03}, {0.03, 0.03, 0.03}, 0.004));
                       }),
                       "negative on the grid boundary"));
}

TEST(GeometryDecimate, KeepsAClosedManifoldClosed) {
  // A marching-tetrahedra torus (slivers everywhere) down to 800 faces: still closed, genus 1, and
  // close to the original volume.
  const Mesh fine = geometry::extract_isosurface(
      torus_field, geometry::grid_around({-0.052, -0.052, -0.012}, {0.052, 0.052, 0.012}, 0.0015), true);
  ASSERT_GT(fine.num_faces(), 50000);
  const geometry::DecimateResult r = geometry::decimate(fine, 800);
  EXPECT_EQ(r.faces_after, 800);
  EXPECT_EQ(r.mesh.num_faces(), 800);
  const geometry::EdgeReport e = geometry::check_edges(r.mesh);
  EXPECT_TRUE(e.watertight()) << e.str();
  EXPECT_EQ(euler(r.mesh), 0);
  EXPECT_NEAR(geometry::signed_volume(r.mesh), geometry::signed_volume(fine),
              0.02 * geometry::signed_volume(fine));
  Mesh c = r.mesh;
  const geometry::CleanReport cr = geometry::clean(c);
  EXPECT_EQ(cr.merged_vertices + cr.dropped_faces, 0);
  // Deterministic.
  EXPECT_EQ(geometry::decimate(fine, 800).mesh.vertices, r.mesh.vertices);
}

TEST(GeometryDecimate, KeepsTheBoundaryOfAnOpenMesh) {
  const Mesh m = open_sphere();
  const geometry::EdgeReport before = geometry::check_edges(m);
  ASSERT_GT(before.boundary_edges, 0);
  const geometry::DecimateResult r = geometry::decimate(m, 300);
  const geometry::EdgeReport after = geometry::check_edges(r.mesh);
  EXPECT_EQ(after.boundary_edges, before.boundary_edges);
  EXPECT_EQ(after.non_manifold_edges + after.misoriented_edges, 0);
  EXPECT_EQ(boundary_positions(r.mesh), boundary_positions(m));
  EXPECT_LE(r.faces_after, 300);
  EXPECT_GT(r.max_error, 0);
}

}  // namespace
}  // namespace hoidini::test
