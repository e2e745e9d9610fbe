// The built-in object library (assets/objects, made by tools/make_objects): regenerating it gives
// the committed files byte for byte, and every object is a closed, outward, manifold mesh of
// household size, resting on z = 0, centred in x and y, that loads back through mesh_io and that
// the inside test reads correctly just under and just above its surface.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "geometry/mesh_io.h"
#include "geometry/sampling.h"
#include "geometry/scene.h"
#include "geometry/topology.h"
#include "nn/rng.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

namespace fs = std::filesystem;

std::string read_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

nlohmann::json index_json() {
  return nlohmann::json::parse(read_bytes(fs::path(HOIDINI_ASSETS_DIR) / "index.json"));
}

TEST(GeometryObjects, RegeneratesByteIdentical) {
  const fs::path out = work_dir("geometry_objects");
  for (const auto& e : fs::directory_iterator(out)) fs::remove(e.path());
  const std::string cmd = std::string(HOIDINI_MAKE_OBJECTS) + " --out " + out.string() + " > " +
                          (out / "make_objects.log").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << read_bytes(out / "make_objects.log");
  fs::remove(out / "make_objects.log");
  std::set<std::string> committed, made;
  for (const auto& e : fs::directory_iterator(HOIDINI_ASSETS_DIR))
    committed.insert(e.path().filename().string());
  for (const auto& e : fs::directory_iterator(out)) made.insert(e.path().filename().string());
  EXPECT_EQ(committed, made);
  for (const std::string& name : committed)
    EXPECT_TRUE(read_bytes(fs::path(HOIDINI_ASSETS_DIR) / name) == read_bytes(out / name))
        << name << " differs from a fresh tools/make_objects run: regenerate assets/objects";
}

TEST(GeometryObjects, TheLibraryHasTheRequiredObjects) {
  const nlohmann::json index = index_json();  // kept: a range-for over a temporary's member dangles
  std::set<std::string> names;
  for (const auto& o : index["objects"]) names.insert(o["name"].get<std::string>());
  for (const char* n :
       {"mug", "bottle", "box", "ball", "bowl", "can", "phone", "camera", "hammer", "wine_glass"})
    EXPECT_TRUE(names.count(n)) << n;
}

// The held-out objects are variants of training kinds: their prompts use words the model knows.
TEST(GeometryObjects, HeldOutObjectsAreVariantsOfTrainingKinds) {
  const nlohmann::json index = index_json();
  std::set<std::string> training, held_out;
  for (const auto& o : index["objects"]) {
    if (!o["held_out"].get<bool>()) {
      EXPECT_EQ(o["kind"], o["name"]);
      training.insert(o["name"].get<std::string>());
    }
  }
  for (const auto& o : index["objects"])
    if (o["held_out"].get<bool>()) {
      EXPECT_TRUE(training.count(o["kind"].get<std::string>())) << o["name"];
      held_out.insert(o["name"].get<std::string>());
    }
  EXPECT_EQ(held_out, (std::set<std::string>{"tall_mug", "slim_bottle", "tea_box"}));
}

TEST(GeometryObjects, EachIsAClosedHouseholdObjectAtRest) {
  const nlohmann::json index = index_json();
  ASSERT_GE(index["objects"].size(), 10u);
  for (const auto& o : index["objects"]) {
    const std::string name = o["name"];
    SCOPED_TRACE(name);
    const geometry::LoadedMesh l =
        geometry::load_mesh((fs::path(HOIDINI_ASSETS_DIR) / o["file"].get<std::string>()).string());
    const geometry::Mesh& m = l.mesh;
    EXPECT_EQ(l.units, geometry::Units::Metres);
    EXPECT_EQ(l.clean.merged_vertices + l.clean.dropped_faces + l.clean.dropped_vertices, 0);
    EXPECT_EQ(m.num_vertices(), o["vertices"].get<int64_t>());
    EXPECT_EQ(m.num_faces(), o["faces"].get<int64_t>());
    EXPECT_GE(m.num_faces(), 500);
    EXPECT_LE(m.num_faces(), 5000);
    const geometry::EdgeReport e = geometry::check_edges(m);
    EXPECT_TRUE(e.watertight()) << e.str();
    EXPECT_GT(geometry::signed_volume(m), 0);  // outward
    const geometry::Bounds b = geometry::bounds(m);
    EXPECT_EQ(b.lo[2], 0.0f);  // resting on the table plane
    EXPECT_NEAR(b.center()[0], 0, 1e-6);
    EXPECT_NEAR(b.center()[1], 0, 1e-6);
    EXPECT_GT(b.diagonal(), 0.05);  // hand-held household sizes
    EXPECT_LT(b.diagonal(), 0.5);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(b.size()[k], o["dimensions_m"][k].get<double>(), 1e-4);
  }
}

TEST(GeometryObjects, InsideTestReadsEachSurface) {
  // Points 0.4 mm under and over sampled surface points (the thinnest wall is 3 mm). Near a
  // concave crease the offset point can come closer to the other face than to its own; those are
  // skipped, the rest must all be classified right.
  const nlohmann::json index = index_json();
  ASSERT_GE(index["objects"].size(), 10u);
  const float eps = 4e-4f;
  for (const auto& o : index["objects"]) {
    const std::string name = o["name"];
    const geometry::Mesh m =
        geometry::load_mesh((fs::path(HOIDINI_ASSETS_DIR) / o["file"].get<std::string>()).string()).mesh;
    const geometry::Scene s(m);
    nn::Rng rng(17);
    const int n = 500;
    const geometry::SurfaceSamples p = geometry::sample_surface(m, n, rng);
    int wrong = 0, skipped = 0;
    for (int i = 0; i < n; ++i) {
      geometry::Vec3f in, out;
      for (int k = 0; k < 3; ++k) {
        in[k] = p.points[3 * i + k] - eps * p.normals[3 * i + k];
        out[k] = p.points[3 * i + k] + eps * p.normals[3 * i + k];
      }
      if (s.closest_point(in).sq_dist < 0.81f * eps * eps ||
          s.closest_point(out).sq_dist < 0.81f * eps * eps) {
        ++skipped;
        continue;
      }
      wrong += !s.inside(in) + s.inside(out);
    }
    EXPECT_EQ(wrong, 0) << name;
    EXPECT_LT(skipped, n / 20) << name;
  }
}

}  // namespace
}  // namespace hoidini::test
