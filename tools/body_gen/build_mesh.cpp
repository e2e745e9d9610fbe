#include "body_gen/build_mesh.h"

#include <algorithm>

#include "nn/check.h"

namespace hoidini::body_gen {

double target_edge(const BodyShape& shape, V3 p) {
  const double wrist = shape.joints()[21].x;  // the hands start here (|x|), the arms are along x
  const double ax = std::abs(p.x);
  if (ax > wrist + 0.085) return 0.0075;  // fingers
  if (ax > wrist - 0.01) return 0.011;    // palm
  if (ax > wrist - 0.15) return 0.011 + (wrist - 0.01 - ax) / 0.14 * 0.029;
  if (p.z > 1.47) return 0.022;  // head and face
  if (p.z < 0.12) return 0.024;  // feet
  return 0.040;
}

TriMesh build_rest_mesh(const BodyShape& shape) {
  const double m = 0.012;  // grid margin around the shape
  const double wx = shape.joints()[21].x, wy = shape.joints()[21].y, wz = shape.joints()[21].z;
  Grid g;
  // Fine (2 mm) where the hands are; 6 mm elsewhere. The hands lie in a slab of y and z, so only
  // that slab of the torso is fine in those axes.
  const double hx = std::max(-shape.bounds_lo(0), shape.bounds_hi(0)) + m;
  g.c[0] = axis_coords(-hx, hx, 0.008, {{wx - 0.05, hx, 0.002}, {-hx, -wx + 0.05, 0.002}}, 0.15);
  g.c[1] = axis_coords(shape.bounds_lo(1) - m, shape.bounds_hi(1) + m, 0.008, {{wy - 0.06, wy + 0.11, 0.002}},
                       0.15);
  g.c[2] = axis_coords(shape.bounds_lo(2) - m, shape.bounds_hi(2) + m, 0.008,
                       {{wz - 0.06, wz + 0.03, 0.002}, {1.50, 1.66, 0.004}}, 0.15);
  TriMesh mesh = extract_surface([&](V3 p) { return shape.sdf(p); }, g);
  const std::string raw = closed_sphere_problem(mesh);
  HOI_CHECK(raw.empty(), "extracted body surface: ", raw);
  SimplifyOptions opt;
  opt.max_edge = [&](V3 p) { return target_edge(shape, p); };
  simplify(mesh, opt);
  relax(
      mesh, [&](V3 p) { return shape.sdf(p); }, 4);
  const std::string done = closed_sphere_problem(mesh);
  HOI_CHECK(done.empty() && signed_volume(mesh) > 0,
            "simplified body surface: ", done.empty() ? "inside out" : done);
  return mesh;
}

}  // namespace hoidini::body_gen
