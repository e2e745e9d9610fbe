// make_objects: builds the built-in object library, assets/objects/<name>.ply and index.json.
//
// Each object is a signed-distance field of household-object size in metres (tools/object_sdf.h),
// extracted by marching tetrahedra (geometry/isosurface.h) and decimated to a face budget with the
// topology-preserving quadric decimator (geometry/decimate.h). The result is checked (closed, manifold,
// outward, no coincident vertices, no zero-area faces, 500..5000 faces) and moved to rest on z = 0, centred
// in x and y by its bounding box. The output is deterministic to the byte:
// tests/unit/test_geometry_objects.cpp regenerates it and compares with the committed files.
//
//   make_objects [--out DIR]   (default: assets/objects)
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "geometry/clean.h"
#include "geometry/decimate.h"
#include "geometry/isosurface.h"
#include "geometry/mesh_io.h"
#include "geometry/topology.h"
#include "nn/check.h"
#include "object_sdf.h"

namespace hoidini::tools {
namespace {

using geometry::Mesh;
using geometry::Vec3d;
using sdf::P2;

struct ObjectSpec {
  std::string name, description;
  Vec3d lo, hi;  // bounds of the solid before centring, for the grid
  double step;   // grid spacing: at most a third of the thinnest wall
  int64_t target_faces;
  int genus;  // handles: 1 for the mug, else 0; checked, as a thin wall could break open
  std::function<double(const Vec3d&)> field;
  // What the object is, for prompts and the actions it takes part in (empty: its name), and whether
  // it is held out of training: a variant of a kind's shape that only evaluation sees.
  std::string kind = {};
  bool held_out = false;
};

// Profile points (r_of(z), z) for z from z0 to z1 in n steps.
std::vector<P2> curve(double z0, double z1, int n, const std::function<double(double)>& r_of) {
  std::vector<P2> v;
  for (int i = 0; i <= n; ++i) {
    const double z = z0 + (z1 - z0) * i / n;
    v.push_back({r_of(z), z});
  }
  return v;
}

std::vector<P2> join(std::initializer_list<std::vector<P2>> parts) {
  std::vector<P2> v;
  for (const auto& p : parts) v.insert(v.end(), p.begin(), p.end());
  return v;
}

double safe_sqrt(double x) {
  return std::sqrt(std::max(x, 0.0));
}

// A mug of outer radius r and height h, 4.5 mm wall, 7 mm floor; the handle a torus of ring radius
// `ring` centred at (handle_x, 0, handle_z), fused to the body; lo, hi the grid's bounds.
ObjectSpec mug_of(std::string name, std::string description, double r, double h, double handle_x, double handle_z,
                  double ring, Vec3d lo, Vec3d hi) {
  auto outer = std::make_shared<sdf::Revolved>(std::vector<P2>{{0, 0}, {r - 0.002, 0}, {r, 0.002}, {r, h}, {0, h}});
  auto cavity = std::make_shared<sdf::Revolved>(
      std::vector<P2>{{0, 0.007}, {r - 0.0065, 0.007}, {r - 0.0045, 0.009}, {r - 0.0045, 0.2}, {0, 0.2}});
  return {std::move(name), std::move(description), lo, hi, 0.0013, 4000, 1, [=](const Vec3d& p) {
            const double handle = sdf::torus(p, {handle_x, 0, handle_z}, 0, 2, ring, 0.0055);
            return sdf::subtract(sdf::smin((*outer)(p), handle, 0.004), (*cavity)(p));
          }};
}

ObjectSpec mug() {
  return mug_of("mug", "ceramic mug with a ring handle", 0.041, 0.096, 0.046, 0.05, 0.022, {-0.042, -0.042, 0},
                {0.074, 0.042, 0.096});
}

ObjectSpec bottle() {
  auto body = std::make_shared<sdf::Revolved>(std::vector<P2>{{0, 0},
                                                              {0.031, 0},
                                                              {0.034, 0.003},
                                                              {0.034, 0.150},
                                                              {0.032, 0.162},
                                                              {0.026, 0.178},
                                                              {0.018, 0.192},
                                                              {0.0135, 0.200},
                                                              {0.0135, 0.212},
                                                              {0.0155, 0.212},
                                                              {0.0155, 0.232},
                                                              {0.0145, 0.234},
                                                              {0, 0.234}});
  return {"bottle",
          "plastic water bottle with a screw cap",
          {-0.034, -0.034, 0},
          {0.034, 0.034, 0.234},
          0.0018,
          2500,
          0,
          [=](const Vec3d& p) { return (*body)(p); }};
}

ObjectSpec box() {
  return {"box",
          "cardboard cracker box",
          {-0.079, -0.030, 0},
          {0.079, 0.030, 0.212},
          0.0025,
          1500,
          0,
          [](const Vec3d& p) {
            return sdf::round_box(p, {0, 0, 0.106}, {0.079, 0.030, 0.106}, 0.004);
          }};
}

ObjectSpec ball() {
  return {"ball",
          "toy ball, 70 mm",
          {-0.035, -0.035, 0},
          {0.035, 0.035, 0.07},
          0.0016,
          1500,
          0,
          [](const Vec3d& p) {
            return sdf::sphere(p, {0, 0, 0.035}, 0.035);
          }};
}

ObjectSpec bowl() {
  // A foot ring, a wall curving out to 80 mm at the rim, 4 mm thick; the cavity is open at the top.
  const auto out_r = [](double z) {
    return 0.040 + 0.040 * safe_sqrt(1 - (0.065 - z) * (0.065 - z) / (0.059 * 0.059));
  };
  const auto in_r = [](double z) {
    return 0.036 + 0.040 * safe_sqrt(1 - (0.065 - z) * (0.065 - z) / (0.055 * 0.055));
  };
  std::vector<P2> inner = curve(0.010, 0.065, 24, in_r);
  std::reverse(inner.begin(), inner.end());
  auto wall = std::make_shared<sdf::Revolved>(join({{{0, 0.005}, {0.030, 0.005}, {0.031, 0}, {0.038, 0}},
                                                    curve(0.006, 0.065, 24, out_r),
                                                    inner,
                                                    {{0, 0.010}}}));
  return {"bowl",
          "ceramic bowl on a foot ring",
          {-0.08, -0.08, 0},
          {0.08, 0.08, 0.065},
          0.0013,
          3500,
          0,
          [=](const Vec3d& p) { return (*wall)(p); }};
}

ObjectSpec can() {
  auto body = std::make_shared<sdf::Revolved>(std::vector<P2>{{0, 0.005},
                                                              {0.022, 0.0015},
                                                              {0.025, 0},
                                                              {0.029, 0},
                                                              {0.033, 0.008},
                                                              {0.033, 0.108},
                                                              {0.0285, 0.117},
                                                              {0.0285, 0.1225},
                                                              {0.0265, 0.1225},
                                                              {0.0262, 0.1185},
                                                              {0, 0.1185}});
  return {"can",
          "aluminium soda can, 330 ml",
          {-0.033, -0.033, 0},
          {0.033, 0.033, 0.1225},
          0.0015,
          2000,
          0,
          [=](const Vec3d& p) { return (*body)(p); }};
}

ObjectSpec phone() {
  return {"phone",
          "smartphone lying screen up",
          {-0.0358, -0.0734, 0},
          {0.0358, 0.0734, 0.0078},
          0.0011,
          2000,
          0,
          [](const Vec3d& p) {
            return sdf::extrude(sdf::round_rect(p[0], p[1], 0.0358, 0.0734, 0.009), p[2], 0.0039, 0.0039,
                                0.0015);
          }};
}

ObjectSpec camera() {
  // Compact camera: body 115 x 45 x 68 mm, a lens barrel along -y, a shutter button and a grip.
  return {"camera",
          "compact camera with a lens barrel",
          {-0.0575, -0.0675, 0},
          {0.0575, 0.0225, 0.072},
          0.0014,
          3500,
          0,
          [](const Vec3d& p) {
            const double body = sdf::round_box(p, {0, 0, 0.034}, {0.0575, 0.0225, 0.034}, 0.006);
            const Vec3d q{p[0] - 0.012, p[1], p[2] - 0.034};
            const double barrel = sdf::extrude(sdf::len(q[0], q[2]) - 0.026, p[1], -0.034, 0.014, 0.002);
            const double front = sdf::extrude(sdf::len(q[0], q[2]) - 0.021, p[1], -0.056, 0.0115, 0.0015);
            const double button =
                sdf::extrude(sdf::len(p[0] + 0.035, p[1]) - 0.005, p[2], 0.068, 0.004, 0.001);
            const double grip = sdf::round_box(p, {-0.046, -0.025, 0.034}, {0.008, 0.006, 0.026}, 0.005);
            double d = sdf::smin(body, barrel, 0.003);
            d = sdf::smin(d, front, 0.002);
            d = sdf::smin(d, button, 0.002);
            return sdf::smin(d, grip, 0.004);
          }};
}

ObjectSpec hammer() {
  // Lying on its side: a 300 mm handle along x, the head across it along y.
  return {"hammer",
          "claw hammer lying on its side",
          {-0.012, -0.062, 0},
          {0.293, 0.062, 0.026},
          0.0013,
          3000,
          0,
          [](const Vec3d& p) {
            const double handle = sdf::round_cone(p, {0.0, 0, 0.013}, {0.27, 0, 0.013}, 0.012, 0.010);
            const double head = sdf::round_box(p, {0.28, -0.012, 0.013}, {0.013, 0.034, 0.013}, 0.003);
            const double face =
                sdf::extrude(sdf::len(p[0] - 0.28, p[2] - 0.013) - 0.0125, p[1], -0.050, 0.008, 0.002);
            const double claw = sdf::round_cone(p, {0.28, 0.02, 0.013}, {0.272, 0.058, 0.013}, 0.010, 0.004);
            return sdf::smin(sdf::smin(sdf::smin(handle, head, 0.004), face, 0.003), claw, 0.004);
          }};
}

ObjectSpec wine_glass() {
  // Foot 72 mm across, a 7 mm stem, a bowl 84 mm across with a 3 mm wall, 200 mm tall.
  // The bowl's outer radius over s = 0..1 (z = 92..200 mm): out from the stem, widest (42 mm) at
  // s = 0.7, slightly in at the rim (38 mm), never so flat that the 3 mm offset wall folds over.
  const auto bowl_r = [](double z) {
    const double s = (z - 0.092) / 0.108;
    return 0.006 + 0.044 * safe_sqrt(s * (2 - s)) - 0.012 * s * s;
  };
  std::vector<P2> inner = curve(0.110, 0.200, 30, [&](double z) { return bowl_r(z) - 0.003; });
  std::reverse(inner.begin(), inner.end());
  auto glass = std::make_shared<sdf::Revolved>(join({{{0, 0},
                                                      {0.034, 0},
                                                      {0.036, 0.0015},
                                                      {0.0355, 0.0035},
                                                      {0.012, 0.0055},
                                                      {0.0055, 0.010},
                                                      {0.0035, 0.020},
                                                      {0.0035, 0.084}},
                                                     curve(0.092, 0.200, 36, bowl_r),
                                                     inner,
                                                     {{0, 0.110}}}));
  return {"wine_glass",
          "wine glass: bowl, stem and foot",
          {-0.05, -0.05, 0},
          {0.05, 0.05, 0.2},
          0.001,
          4500,
          0,
          [=](const Vec3d& p) { return (*glass)(p); }};
}

// Held out of training (docs/synthetic_data.md): variants of three kinds for evaluation on unseen shapes.
std::vector<ObjectSpec> held_out() {
  ObjectSpec tall_mug = mug_of("tall_mug", "tall narrow mug with a ring handle", 0.035, 0.118, 0.04, 0.062, 0.024,
                               {-0.036, -0.036, 0}, {0.071, 0.036, 0.118});
  ObjectSpec slim_bottle = bottle();
  slim_bottle.name = "slim_bottle";
  slim_bottle.description = "slim glass bottle, 0.8 x the width and 1.1 x the height of the water bottle";
  const auto base = slim_bottle.field;
  slim_bottle.field = [base](const Vec3d& p) {
    // A scaled copy: the field of the unscaled bottle times the smallest scale stays a lower bound
    // of the distance, which is all the isosurface needs.
    return 0.8 * base({p[0] / 0.8, p[1] / 0.8, p[2] / 1.1});
  };
  for (int k : {0, 1}) slim_bottle.lo[k] *= 0.8, slim_bottle.hi[k] *= 0.8;
  slim_bottle.hi[2] *= 1.1;
  ObjectSpec tea_box = box();
  tea_box.name = "tea_box";
  tea_box.description = "tea box, 100 x 60 x 160 mm";
  tea_box.lo = {-0.05, -0.03, 0};
  tea_box.hi = {0.05, 0.03, 0.16};
  tea_box.field = [](const Vec3d& p) { return sdf::round_box(p, {0, 0, 0.08}, {0.05, 0.03, 0.08}, 0.004); };
  std::vector<ObjectSpec> v = {tall_mug, slim_bottle, tea_box};
  v[0].kind = "mug", v[1].kind = "bottle", v[2].kind = "box";
  for (ObjectSpec& o : v) o.held_out = true;
  return v;
}

std::vector<ObjectSpec> library() {
  std::vector<ObjectSpec> v = {mug(), bottle(), box(), ball(), bowl(), can(), phone(), camera(), hammer(), wine_glass()};
  for (ObjectSpec& o : held_out()) v.push_back(std::move(o));
  return v;
}

// Builds, checks and places one object.
Mesh build(const ObjectSpec& o) {
  const Mesh fine = geometry::extract_isosurface(o.field, geometry::grid_around(o.lo, o.hi, o.step), true);
  const auto fine_edges = geometry::check_edges(fine);
  HOI_CHECK(fine_edges.watertight(), o.name, ": isosurface is not watertight: ", fine_edges.str());
  const int64_t euler = fine.num_vertices() - fine_edges.edges + fine.num_faces();
  HOI_CHECK(euler == 2 - 2 * o.genus, o.name, ": Euler characteristic ", euler, ", expected ",
            2 - 2 * o.genus, " (a wall thinner than the grid broke open)");
  Mesh m = geometry::decimate(fine, o.target_faces).mesh;
  const geometry::Bounds b = geometry::bounds(m);
  geometry::translate(m, {-b.center()[0], -b.center()[1], -double(b.lo[2])});

  const auto edges = geometry::check_edges(m);
  HOI_CHECK(edges.watertight(), o.name, ": simplified mesh is not watertight: ", edges.str());
  HOI_CHECK(m.num_faces() >= 500 && m.num_faces() <= 5000, o.name, ": ", m.num_faces(),
            " faces, outside 500..5000");
  HOI_CHECK(geometry::signed_volume(m) > 0, o.name, ": not outward oriented");
  Mesh copy = m;
  const geometry::CleanReport c = geometry::clean(copy);
  HOI_CHECK(c.merged_vertices == 0 && c.dropped_faces == 0 && c.dropped_vertices == 0, o.name,
            ": coincident or unused vertices after decimation");
  for (double a : geometry::face_areas(m)) HOI_CHECK(a > 0, o.name, ": a face of zero area");
  return m;
}

double round4(double x) {
  return std::round(x * 1e4) / 1e4;
}

int run(const std::string& out_dir) {
  std::filesystem::create_directories(out_dir);
  nlohmann::ordered_json index = nlohmann::ordered_json::array();
  const std::vector<ObjectSpec> objects = library();
  std::vector<Mesh> meshes(objects.size());
  std::vector<std::string> errors(objects.size());
  // Objects are independent: build them in parallel (exceptions may not leave an OpenMP loop).
#pragma omp parallel for schedule(dynamic, 1)
  for (size_t i = 0; i < objects.size(); ++i) {
    try {
      meshes[i] = build(objects[i]);
    } catch (const std::exception& e) {
      errors[i] = e.what();
    }
  }
  for (const std::string& e : errors) HOI_CHECK(e.empty(), e);
  for (size_t i = 0; i < objects.size(); ++i) {
    const ObjectSpec& o = objects[i];
    const Mesh& m = meshes[i];
    const std::string file = o.name + ".ply";
    geometry::write_mesh(m, out_dir + "/" + file);
    const Vec3d size = geometry::bounds(m).size();
    index.push_back({{"name", o.name},
                     {"kind", o.kind.empty() ? o.name : o.kind},
                     {"held_out", o.held_out},
                     {"description", o.description},
                     {"file", file},
                     {"dimensions_m", {round4(size[0]), round4(size[1]), round4(size[2])}},
                     {"vertices", m.num_vertices()},
                     {"faces", m.num_faces()}});
    std::printf("%-11s %7.4f x %7.4f x %7.4f m  %5lld vertices  %5lld faces\n", o.name.c_str(), size[0],
                size[1], size[2], static_cast<long long>(m.num_vertices()),
                static_cast<long long>(m.num_faces()));
  }
  std::ofstream(out_dir + "/index.json") << nlohmann::ordered_json{{"units",
                                                                    "metres, Z up, base at z = 0, "
                                                                    "centred in x and y"},
                                                                   {"objects", index}}
                                                .dump(2)
                                         << "\n";
  return 0;
}

}  // namespace
}  // namespace hoidini::tools

int main(int argc, char** argv) {
  std::string out = "assets/objects";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
    } else {
      std::fprintf(stderr, "usage: make_objects [--out DIR]\n");
      return 2;
    }
  }
  try {
    return hoidini::tools::run(out);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_objects: %s\n", e.what());
    return 1;
  }
}
