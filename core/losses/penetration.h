// Phase-2 penetration term (spec 11.2 HandIntersectionLoss), per frame the sum over six directions
// of
//
//   pen(A -> B) = (1 / n_in) sum over the n_in points v of A inside B of sqrt(|v - NN(v; B)|^2 + 1e-8)
//
// (0 when no point is inside), the value the mean over frames. A, B: the two watertight hand meshes
// (body_model.h HandMesh: vertices plus the wrist cap at the mean of the rim) and the object's
// template. The directions: each hand in the object (the object fixed: no gradient to its pose), each
// hand in the other (gradients reach both hands), and the object in each hand (the gradient reaches
// the hand's face). Where paper and reference differ (spec 11.3 [DIFF]), docs/decisions.md:
// - the paper's inside test and nearest point: geometry::Scene's ray cast with the hit-normal check,
//   and the closest point of B's SURFACE (not a +x parity count and the nearest vertex);
// - the paper's symmetric sum: the object's points inside a hand count too. They are what the metric
//   measures in a closed grasp (a mug's wall inside the fingers, 17 mm deep, measured: docs/dno.md),
//   and the reference's three directions never see them;
// - the reference's reduction, a mean of distances over the inside points, which its weight (0.05)
//   goes with: the paper's squared distance over |V_A| was below 1e-6 of the task loss through every
//   step of a grasp (measured), a term that does nothing.
//
// The selection (which points are inside, and the face and barycentrics of their closest surface
// point) is computed once per step by select(), in float with Embree, and held fixed by evaluate():
// the gradient of d = |v - q| is (v - q) / d to v and, for a hand B, -(v - q) / d bary_k to B's face
// vertices. Frozen barycentrics give the exact gradient of the distance to the surface (the closest
// point is a minimum over the surface), and make finite differences possible.
//
// Cost: a hand's points are tested against the object in the object's rest frame, where its BVH is
// built once, and only when they fall in its bounding box; there a grid of cells known to lie wholly
// inside or outside the object (classified once, at construction) answers without a ray for points
// away from the surface. Against a hand, a point (of the other hand or the object) is tested only
// when it falls in that hand's bounding box (the hand's BVH is built only for such frames). Closest
// points are queried only for points found inside.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/mesh.h"
#include "geometry/scene.h"
#include "losses/body_vertices.h"
#include "losses/common.h"

namespace hoidini::losses {

// The six directions of the per-frame sum.
enum class PenetrationPair : uint8_t {
  LeftInObject = 0,
  RightInObject = 1,
  LeftInRight = 2,
  RightInLeft = 3,
  ObjectInLeft = 4,
  ObjectInRight = 5
};
inline constexpr int kPenetrationPairs = 6;
static_assert(kPenetrationPairs == int(PenetrationPair::ObjectInRight) + 1, "every direction has a slot");

// Hand A's and hand B's indices of a direction (0 left, 1 right), -1 for the object.
std::array<int, 2> pair_hands(PenetrationPair pair);

// A point of A found inside B, and the closest point of B's surface (face of B, barycentrics).
struct PenetrationHit {
  int32_t sample = 0, frame = 0;
  PenetrationPair pair = PenetrationPair::LeftInObject;
  int32_t point = 0;  // A's local point: a hand vertex index (vertices.size() for the cap), or an object vertex
  int32_t face = 0;   // an object face, or a face of hand B
  float bary[3] = {};
};

struct PenetrationSelection {
  int64_t batch = 0, frames = 0;
  std::vector<PenetrationHit> hits;  // ordered by sample, frame, pair, point
};

class HandPenetration {
 public:
  // object: the object's rest-frame mesh (the 3000-face template, closed and outward). Keeps a copy
  // of the layout's hand meshes.
  HandPenetration(const BodyLossVertices& layout, geometry::Mesh object);

  // verts [B, F, n, 3] (the loss subset), obj_rot [B, F, 3, 3], obj_trans [B, F, 3].
  template <class T>
  PenetrationSelection select(CView<T> verts, CView<T> obj_rot, CView<T> obj_trans) const;
  // The value [B] and gradient (added to d_verts) with the selection held fixed.
  template <class T>
  void evaluate(View<T> loss, View<T> d_verts, CView<T> verts, CView<T> obj_rot, CView<T> obj_trans,
                const PenetrationSelection& selection, T grad_scale) const;
  // select, then evaluate.
  template <class T>
  void operator()(View<T> loss, View<T> d_verts, CView<T> verts, CView<T> obj_rot, CView<T> obj_trans,
                  T grad_scale) const;

  const geometry::Scene& object() const { return object_; }
  // The inside test of a rest-frame point against the object, as select() makes it: the grid where
  // a cell is wholly inside or outside, else the ray cast (geometry::Scene::inside).
  bool inside_object(const geometry::Vec3f& rest_point) const;

  static constexpr int kGridCells = 32;  // along the object's longest side

 private:
  std::array<HandRows, 2> hands_;
  int64_t rows_;  // the subset's size
  geometry::Scene object_;
  geometry::Bounds bounds_;  // of the rest-frame object
  // Cells of the bounding box: 0 wholly outside, 1 wholly inside, 2 near the surface.
  float cell_ = 0;
  std::array<int32_t, 3> dims_{};
  std::vector<uint8_t> cells_;
};

}  // namespace hoidini::losses
