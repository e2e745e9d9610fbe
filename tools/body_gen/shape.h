// The built-in body's shape: the rest joints of the 52-joint skeleton and a signed-distance field
// made of ellipsoids, rounded cones and a rounded box per bone, joined by smooth unions.
//
// Every primitive belongs to one joint (the bone it models); skinning starts from that ownership.
// The field is 1-Lipschitz (exact distances for cones and boxes, a lower bound for ellipsoids, and
// the polynomial smooth minimum keeps the bound), which lets the surface extraction skip blocks.
#pragma once

#include <array>
#include <vector>

#include "body/skeleton.h"
#include "body_gen/vec.h"

namespace hoidini::body_gen {

struct Primitive {
  enum class Kind { Ellipsoid, RoundCone, RoundBox } kind;
  V3 a, b;                // ellipsoid/box centre in a; cone axis a -> b
  V3 half;                // ellipsoid semi-axes, box half extents (before rounding)
  double r1 = 0, r2 = 0;  // cone radii at a and b; box rounding radius in r1
  int owner = 0;          // joint whose bone the primitive models; -1: the torso, owned by height
  double distance(V3 p) const;
};

class BodyShape {
 public:
  BodyShape();
  const std::array<V3, body::kJoints>& joints() const { return joints_; }
  const std::vector<Primitive>& primitives() const { return prims_; }
  double sdf(V3 p) const { return eval(root_, p); }
  // The joint that owns the surface at p: the owner of the nearest primitive (torso by height).
  int owner(V3 p) const;
  // Tips of the end bones (head top, toes, finger tips), for bone segments of end joints.
  V3 bone_end(int joint) const;
  double bounds_lo(int axis) const { return lo_[axis]; }
  double bounds_hi(int axis) const { return hi_[axis]; }

 private:
  struct Node {
    int prim = -1;                             // a leaf when >= 0
    std::vector<std::pair<int, double>> kids;  // (node, blend radius), folded in order
    V3 c;                                      // bounding sphere
    double radius = 0, slope = 1, margin = 0;  // lower bound slope*(|p-c|-radius) - margin
  };
  int leaf(const Primitive& p);
  int group(std::vector<std::pair<int, double>> kids);
  double eval(int node, V3 p) const;
  double lower_bound(int node, V3 p) const;
  void build();

  std::array<V3, body::kJoints> joints_{};
  std::array<V3, body::kJoints> ends_{};
  std::vector<Primitive> prims_;
  std::vector<Node> nodes_;
  int root_ = -1;
  V3 lo_, hi_;
};

}  // namespace hoidini::body_gen
