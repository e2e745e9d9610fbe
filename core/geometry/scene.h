// Embree 3 queries against one triangle mesh: first ray hit, inside test, closest surface point and
// signed distance. This is the penetration primitive of DESIGN.md 4 (the paper's semantics, spec
// 11.3 [DIFF]): inside by a ray cast with the hit-normal check, depth from the closest SURFACE point.
//
// Inside rule: a ray from p in direction d first hits face f, with outward unit normal n_f. If
// dot(d, n_f) > 0 the ray is leaving the solid there, so p is inside; a miss, or a hit on a face
// that looks back at p (dot < 0, or a grazing dot == 0), votes outside. One ray misjudges a point
// when it runs through an edge or a crack of an imperfect mesh, so three rays in fixed, skewed,
// mutually orthogonal directions vote and the majority decides (the third is cast only when the first two
// disagree). Fixed directions keep the answer deterministic. It needs a closed, outward-oriented
// mesh (topology.h); on an open mesh it is the same rule, applied to whatever is hit.
//
// A built Scene is immutable: every query is const, thread-safe, and usable from OpenMP loops. The
// batched forms run an OpenMP loop themselves (serially when already inside a parallel region).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "geometry/mesh.h"
#include "nn/tensor.h"

namespace hoidini::geometry {

struct RayHit {
  bool hit = false;
  float t = std::numeric_limits<float>::infinity();  // distance along the unit direction
  int32_t face = -1;
};

struct ClosestPoint {
  Vec3f point{};  // on the surface
  Vec3f bary{};   // weights of the face's three vertices: point = sum bary[k] * v_k, summing to 1
  int32_t face = -1;
  float sq_dist = std::numeric_limits<float>::infinity();  // |p - point|^2
};

class Scene {
 public:
  // Copies the mesh and builds the BVH. Throws Error on an invalid or face-less mesh.
  explicit Scene(Mesh mesh);
  ~Scene();
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  const Mesh& mesh() const;
  const std::vector<float>& face_normals() const;  // [F, 3] unit, as the inside rule uses them

  // The three directions of the inside vote, unit length.
  static const std::array<Vec3f, 3>& inside_directions();

  // First hit of origin + t * dir for t in [0, t_max]; dir need not be unit (it is normalised).
  RayHit first_hit(const Vec3f& origin, const Vec3f& dir,
                   float t_max = std::numeric_limits<float>::infinity()) const;
  // The inside vote of one ray (see the rule above).
  bool ray_says_inside(const Vec3f& p, const Vec3f& dir) const;
  bool inside(const Vec3f& p) const;
  ClosestPoint closest_point(const Vec3f& p) const;
  // -|p - closest| inside, +|p - closest| outside.
  float signed_distance(const Vec3f& p) const;

  // Batched over points [N, 3]; outputs have N entries.
  void inside(nn::CView<float> points, nn::View<uint8_t> out) const;
  void closest_points(nn::CView<float> points, nn::View<ClosestPoint> out) const;
  void signed_distances(nn::CView<float> points, nn::View<float> out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hoidini::geometry
