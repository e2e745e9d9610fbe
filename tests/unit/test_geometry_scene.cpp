// Embree queries: the inside test, closest surface point and signed distance against analytic
// answers on a box and a sphere, brute force, batched against single queries, OpenMP loops
// against serial ones, and the majority vote of the inside rays. Prints query timings.
#include <gtest/gtest.h>

#include "support/errors.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "geometry/closest_triangle.h"
#include "geometry/decimate.h"
#include "geometry/sampling.h"
#include "geometry/scene.h"
#include "nn/rng.h"
#include "support/meshes.h"

namespace hoidini::test {
namespace {

using geometry::ClosestPoint;
using geometry::Mesh;
using geometry::Scene;
using geometry::Vec3f;
using namespace geometry;  // the Vec3d operators

std::vector<float> random_points(int n, float extent, uint64_t seed) {
  nn::Rng rng(seed);
  std::vector<float> p(3 * n);
  for (float& x : p) x = static_cast<float>(rng.uniform(-extent, extent));
  return p;
}

Vec3f at(const std::vector<float>& p, int i) {
  return {p[3 * i], p[3 * i + 1], p[3 * i + 2]};
}

// Distance from p to the surface of the box [-h, h], and whether p is inside.
double box_distance(const Vec3f& p, const Vec3f& h, bool* inside) {
  double out = 0, in = 1e30;
  *inside = true;
  for (int k = 0; k < 3; ++k) {
    const double q = std::abs(p[k]) - h[k];
    if (q > 0) *inside = false, out += q * q;
    in = std::min(in, -q);
  }
  return *inside ? in : std::sqrt(out);
}

TEST(GeometryScene, BoxMatchesAnalyticAnswers) {
  const Vec3f h{0.05f, 0.08f, 0.03f};
  const Scene s(box_mesh(h));
  const std::vector<float> pts = random_points(3000, 0.12f, 1);
  int checked = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3f p = at(pts, i);
    bool inside;
    const double d = box_distance(p, h, &inside);
    if (d < 1e-4) continue;  // too close to call
    ++checked;
    ASSERT_EQ(s.inside(p), inside) << i;
    const ClosestPoint c = s.closest_point(p);
    ASSERT_NEAR(std::sqrt(c.sq_dist), d, 1e-6) << i;
    ASSERT_NEAR(s.signed_distance(p), inside ? -d : d, 1e-6) << i;
  }
  EXPECT_GT(checked, 2900);
}

TEST(GeometryScene, PointsAtKnownDepthsUnderEachFace) {
  const Vec3f h{0.05f, 0.08f, 0.03f};
  const Scene s(box_mesh(h));
  for (int axis = 0; axis < 3; ++axis)
    for (float side : {-1.0f, 1.0f})
      for (float depth : {0.001f, 0.005f, 0.02f}) {
        // Under the middle of the face, `depth` inside and outside.
        Vec3f in{0.3f * h[0], -0.2f * h[1], 0.1f * h[2]}, out = in;
        in[axis] = side * (h[axis] - depth);
        out[axis] = side * (h[axis] + depth);
        EXPECT_TRUE(s.inside(in)) << axis << side << depth;
        EXPECT_FALSE(s.inside(out)) << axis << side << depth;
        EXPECT_NEAR(s.signed_distance(in), -depth, 1e-6);
        EXPECT_NEAR(s.signed_distance(out), depth, 1e-6);
        const ClosestPoint c = s.closest_point(in);
        EXPECT_NEAR(c.point[axis], side * h[axis], 1e-6);
        EXPECT_NEAR(c.sq_dist, depth * depth, 1e-9);
      }
}

TEST(GeometryScene, SphereInsideAndDistance) {
  const float r = 0.05f;
  const Scene s(icosphere(r, 4));  // 5120 faces, inscribed: within 1e-4 inside the sphere
  nn::Rng rng(2);
  for (int i = 0; i < 2000; ++i) {
    // A random direction and a radius away from the surface band.
    Vec3d u{rng.normal(), rng.normal(), rng.normal()};
    u = normalized(u);
    double rho = rng.uniform(0.0, 2.0 * r);
    if (std::abs(rho - r) < 1e-3) rho += 3e-3;
    const Vec3f p{float(rho * u[0]), float(rho * u[1]), float(rho * u[2])};
    ASSERT_EQ(s.inside(p), rho < r) << rho;
    // The surface lies between radius r - 1e-4 and r.
    const double d = std::sqrt(s.closest_point(p).sq_dist);
    if (rho < r) {
      ASSERT_LE(d, r - rho + 1e-6);
      ASSERT_GE(d, r - rho - 1e-4);
    } else {
      ASSERT_GE(d, rho - r - 1e-6);
      ASSERT_LE(d, rho - r + 1e-4);
    }
  }
}

TEST(GeometryScene, ClosestPointIsOnItsFaceAndMatchesBruteForce) {
  const Mesh m = icosphere(0.05f, 3);
  const Scene s(m);
  const std::vector<float> pts = random_points(300, 0.1f, 3);
  for (int i = 0; i < 300; ++i) {
    const Vec3f p = at(pts, i);
    const ClosestPoint c = s.closest_point(p);
    ASSERT_GE(c.face, 0);
    const int32_t* t = m.face(c.face);
    Vec3d q{0, 0, 0};
    double bsum = 0;
    for (int k = 0; k < 3; ++k) {
      ASSERT_GE(c.bary[k], -1e-6f);
      q = q + double(c.bary[k]) * to_d(m.vertex(t[k]));
      bsum += c.bary[k];
    }
    EXPECT_NEAR(bsum, 1, 1e-6);
    EXPECT_NEAR(norm(q - to_d(c.point.data())), 0, 1e-6);
    const Vec3d d = to_d(p.data()) - to_d(c.point.data());
    EXPECT_NEAR(dot(d, d), c.sq_dist, 1e-9);
    double best = 1e30;
    for (int64_t f = 0; f < m.num_faces(); ++f) {
      const int32_t* g = m.face(f);
      const auto tp = closest_on_triangle(to_d(p.data()), to_d(m.vertex(g[0])), to_d(m.vertex(g[1])),
                                          to_d(m.vertex(g[2])));
      best = std::min(best, dot(to_d(p.data()) - tp.point, to_d(p.data()) - tp.point));
    }
    ASSERT_NEAR(c.sq_dist, best, 1e-6 * best + 1e-12) << i;
  }
}

TEST(GeometryScene, ClosestOnTriangleRegions) {
  const Vec3d a{0, 0, 0}, b{1, 0, 0}, c{0, 1, 0};
  const auto near = [](const TrianglePoint& t, const Vec3d& p, const Vec3d& w) {
    return norm(t.point - p) < 1e-12 && norm(t.bary - w) < 1e-12;
  };
  EXPECT_TRUE(near(closest_on_triangle({0.2, 0.3, 1}, a, b, c), {0.2, 0.3, 0}, {0.5, 0.2, 0.3}));  // interior
  EXPECT_TRUE(near(closest_on_triangle({-1, -1, 0}, a, b, c), a, {1, 0, 0}));
  EXPECT_TRUE(near(closest_on_triangle({2, -1, 0}, a, b, c), b, {0, 1, 0}));
  EXPECT_TRUE(near(closest_on_triangle({-1, 2, 0}, a, b, c), c, {0, 0, 1}));
  EXPECT_TRUE(near(closest_on_triangle({0.5, -1, 0}, a, b, c), {0.5, 0, 0}, {0.5, 0.5, 0}));      // edge ab
  EXPECT_TRUE(near(closest_on_triangle({-1, 0.25, 0}, a, b, c), {0, 0.25, 0}, {0.75, 0, 0.25}));  // edge ac
  EXPECT_TRUE(near(closest_on_triangle({1, 1, 0}, a, b, c), {0.5, 0.5, 0}, {0, 0.5, 0.5}));       // edge bc
  // Degenerate (collinear) triangle: the nearest of its edges, no NaN.
  const TrianglePoint d = closest_on_triangle({0.5, 1, 0}, a, b, {2, 0, 0});
  EXPECT_TRUE(near(d, {0.5, 0, 0}, {0.5, 0.5, 0}));
}

TEST(GeometryScene, FirstHit) {
  const Scene s(cube_mesh(0.05f));
  const geometry::RayHit h = s.first_hit({0, 0.01f, 0.02f}, {2, 0, 0});
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.t, 0.05f, 1e-6f);
  EXPECT_TRUE(h.face == 10 || h.face == 11) << h.face;         // the x = +h faces
  EXPECT_FALSE(s.first_hit({0, 0, 0}, {1, 0, 0}, 0.04f).hit);  // t_max before the wall
  EXPECT_FALSE(s.first_hit({0.2f, 0, 0}, {1, 0, 0}).hit);
  EXPECT_TRUE(contains(error_of([&] { s.first_hit({0, 0, 0}, {0, 0, 0}); }), "zero direction"));
}

TEST(GeometryScene, MajorityOverridesARayThroughAHole) {
  // Remove the face the first ray leaves through: that ray now escapes (votes outside), the other
  // two still exit through faces pointing away, so the centre is still inside.
  Mesh m = cube_mesh(0.05f);
  const Vec3f centre{0.001f, 0.002f, 0.003f};
  const int32_t exit_face = Scene(m).first_hit(centre, Scene::inside_directions()[0]).face;
  ASSERT_GE(exit_face, 0);
  m.faces.erase(m.faces.begin() + 3 * exit_face, m.faces.begin() + 3 * exit_face + 3);
  const Scene holed(m);
  EXPECT_FALSE(holed.ray_says_inside(centre, Scene::inside_directions()[0]));
  EXPECT_TRUE(holed.ray_says_inside(centre, Scene::inside_directions()[1]));
  EXPECT_TRUE(holed.inside(centre));
  // A ray aimed exactly at a corner, where three faces meet, still counts as leaving.
  const Vec3f d = Scene::inside_directions()[0];
  Vec3f p;
  for (int k = 0; k < 3; ++k) p[k] = std::copysign(0.05f, d[k]) - 0.02f * d[k];
  EXPECT_TRUE(Scene(cube_mesh(0.05f)).inside(p));
}

TEST(GeometryScene, DirectionsAreUnitAndWellSeparated) {
  const auto& d = Scene::inside_directions();
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(dot(to_d(d[i].data()), to_d(d[i].data())), 1, 1e-6);
    for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(d[i][k]), 0.7f);  // far from every axis
    for (int j = i + 1; j < 3; ++j) EXPECT_LT(std::abs(dot(to_d(d[i].data()), to_d(d[j].data()))), 1e-3);
  }
}

TEST(GeometryScene, BatchedEqualsSingle) {
  const Scene s(icosphere(0.05f, 3));
  const int n = 700;
  const std::vector<float> pts = random_points(n, 0.08f, 4);
  const nn::CView<float> view{pts.data(), nn::Shape{n, 3}};
  std::vector<uint8_t> in(n);
  std::vector<ClosestPoint> cp(n);
  std::vector<float> sd(n);
  s.inside(view, {in.data(), nn::Shape{n}});
  s.closest_points(view, {cp.data(), nn::Shape{n}});
  s.signed_distances(view, {sd.data(), nn::Shape{n}});
  int inside = 0;
  for (int i = 0; i < n; ++i) {
    const Vec3f p = at(pts, i);
    ASSERT_EQ(in[i], s.inside(p) ? 1 : 0);
    const ClosestPoint c = s.closest_point(p);
    ASSERT_EQ(cp[i].face, c.face);
    ASSERT_EQ(cp[i].point, c.point);
    ASSERT_EQ(cp[i].bary, c.bary);
    ASSERT_EQ(cp[i].sq_dist, c.sq_dist);
    ASSERT_EQ(sd[i], s.signed_distance(p));
    inside += in[i];
  }
  EXPECT_GT(inside, 50);  // both kinds of point are exercised
  EXPECT_LT(inside, n - 50);
  std::vector<float> short_out(n - 1);
  EXPECT_TRUE(contains(error_of([&] {
                         s.signed_distances(view, {short_out.data(), nn::Shape{n - 1}});
                       }),
                       "700 points but room for 699"));
  EXPECT_TRUE(contains(error_of([&] {
                         s.inside(view.reshape({n * 3}), {in.data(), nn::Shape{n}});
                       }),
                       "must be [N, 3]"));
}

TEST(GeometryScene, ConcurrentQueriesEqualSerial) {
  const Scene s(icosphere(0.05f, 3));
  const Scene t(box_mesh({0.04f, 0.02f, 0.06f}));
  const int n = 4000;
  const std::vector<float> pts = random_points(n, 0.08f, 5);
  std::vector<float> serial(2 * n), parallel(2 * n);
  std::vector<int> serial_in(2 * n), parallel_in(2 * n);
  for (int i = 0; i < n; ++i) {
    serial[i] = s.closest_point(at(pts, i)).sq_dist;
    serial[n + i] = t.signed_distance(at(pts, i));
    serial_in[i] = s.inside(at(pts, i));
    serial_in[n + i] = t.inside(at(pts, i));
  }
#pragma omp parallel for schedule(dynamic, 7) num_threads(4)
  for (int i = 0; i < n; ++i) {
    // Both scenes from every thread, interleaved, plus a nested batched call.
    parallel[n + i] = t.signed_distance(at(pts, i));
    parallel[i] = s.closest_point(at(pts, i)).sq_dist;
    uint8_t one;
    s.inside(nn::CView<float>{pts.data() + 3 * i, nn::Shape{1, 3}}, {&one, nn::Shape{1}});
    parallel_in[i] = one;
    parallel_in[n + i] = t.inside(at(pts, i));
  }
  EXPECT_EQ(serial, parallel);
  EXPECT_EQ(serial_in, parallel_in);
}

TEST(GeometryScene, RejectsInvalidMeshesAndMoves) {
  EXPECT_TRUE(contains(error_of([] { Scene s{Mesh{}}; }), "no faces"));
  Mesh bad = cube_mesh(0.05f);
  bad.faces[0] = 99;
  EXPECT_TRUE(contains(error_of([&] { Scene s(bad); }), "refers to vertex 99"));
  Scene a(cube_mesh(0.05f));
  Scene b = std::move(a);
  EXPECT_TRUE(b.inside({0, 0, 0}));
  EXPECT_EQ(b.mesh().num_faces(), 12);
  EXPECT_EQ(b.face_normals().size(), 36u);
}

// Timing on the spec's object resolution: 1000 points against a 3000-face mesh, spread over the
// bounding box (deep inside points must look at most faces) and within 1 cm of the surface (as
// hand vertices near an object are).
TEST(GeometryScene, Timing1000PointsOn3000Faces) {
  const geometry::DecimateResult d = geometry::decimate(icosphere(0.05f, 5), 3000);
  ASSERT_EQ(d.mesh.num_faces(), 3000);
  const Scene s(d.mesh);
  const int n = 1000;
  nn::Rng rng(6);
  const geometry::SurfaceSamples near = geometry::sample_surface(d.mesh, n, rng);
  std::vector<float> shell(3 * n);
  for (int i = 0; i < n; ++i) {
    const double off = rng.uniform(-0.01, 0.01);
    for (int k = 0; k < 3; ++k)
      shell[3 * i + k] = static_cast<float>(near.points[3 * i + k] + off * near.normals[3 * i + k]);
  }
  std::vector<uint8_t> in(n);
  std::vector<ClosestPoint> cp(n);
  const auto best_of = [&](auto&& f) {
    double best = 1e30;
    for (int rep = 0; rep < 20; ++rep) {
      const auto t0 = std::chrono::steady_clock::now();
      f();
      best = std::min(
          best, std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
    }
    return best;
  };
  const int threads = omp_get_max_threads();
  for (const auto& [name, pts] : {std::pair{"box", random_points(n, 0.07f, 6)}, std::pair{"shell", shell}}) {
    const nn::CView<float> view{pts.data(), nn::Shape{n, 3}};
    for (int nt : {1, threads}) {
      omp_set_num_threads(nt);
      const double t_in = best_of([&] { s.inside(view, {in.data(), nn::Shape{n}}); });
      const double t_cp = best_of([&] { s.closest_points(view, {cp.data(), nn::Shape{n}}); });
      std::printf(
          "[timing] %s points, %d thread(s), 1000 points, 3000 faces: inside %.0f us, closest point %.0f "
          "us\n",
          name, nt, t_in, t_cp);
      const std::string key = std::string(name) + (nt == 1 ? "_1_thread" : "_all_threads");
      RecordProperty("inside_us_" + key, static_cast<int>(t_in));
      RecordProperty("closest_us_" + key, static_cast<int>(t_cp));
    }
  }
  omp_set_num_threads(threads);
}

}  // namespace
}  // namespace hoidini::test
