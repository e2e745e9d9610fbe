// The real `hoidini demo-animation` binary, end to end: the GLB passes the Khronos glTF-Validator, the
// JSON has the documented fields (docs/animation-json.md), and the motion does what the demo says,
// measured here on the JSON alone with the library's forward kinematics, skinning and Embree queries:
// the object is lifted at least 20 cm and ends where it started, the grasping hand's contact anchors
// touch it while it is held, no hand vertex is ever inside it, the feet stay planted. Bad arguments
// fail with one line and leave no file.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "body/builtin_body.h"
#include "body/kinematics.h"
#include "body/rotations.h"
#include "body/skinning.h"
#include "geometry/mesh_io.h"
#include "geometry/scene.h"
#include "support/commands.h"
#include "support/twin.h"
#include "support/assets.h"

namespace hoidini::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

CommandResult demo(const std::string& args) {
  return run_command(std::string(HOIDINI_CLI) + " demo-animation " + args);
}

const body::BodyModel& builtin() {
  static const body::BodyModel& m = builtin_body();
  return m;
}

using V3 = std::array<double, 3>;
double dist(const V3& a, const V3& b) {
  return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}
V3 at(const json& row) {
  return {row[0].get<double>(), row[1].get<double>(), row[2].get<double>()};
}
// (x, y, z, w) -> row-major 3x3
std::array<double, 9> matrix(const json& xyzw) {
  const double q[4] = {xyzw[3].get<double>(), xyzw[0].get<double>(), xyzw[1].get<double>(),
                       xyzw[2].get<double>()};
  std::array<double, 9> r;
  body::quaternion_to_matrix<double>(r.data(), q);
  return r;
}
V3 rigid(const std::array<double, 9>& r, const V3& t, const V3& v) {
  V3 o;
  for (int i = 0; i < 3; ++i) o[i] = r[3 * i] * v[0] + r[3 * i + 1] * v[1] + r[3 * i + 2] * v[2] + t[i];
  return o;
}
V3 unrigid(const std::array<double, 9>& r, const V3& t, const V3& p) {
  const V3 d{p[0] - t[0], p[1] - t[1], p[2] - t[2]};
  V3 o;
  for (int i = 0; i < 3; ++i) o[i] = r[i] * d[0] + r[3 + i] * d[1] + r[6 + i] * d[2];
  return o;
}

// One frame of the JSON's body, posed by the library: world joints and the given vertices.
struct Frame {
  std::vector<double> joints, vertices;
};
Frame pose_frame(const json& j, int64_t f, const body::SkinSet& set) {
  const int J = body::kJoints;
  std::vector<double> local(J * 9), global(J * 9), root(3);
  for (int k = 0; k < J; ++k) {
    const auto r = matrix(j["joint_rotations"]["quaternion"][f][k]);
    std::copy(r.begin(), r.end(), local.begin() + 9 * k);
  }
  const V3 t = at(j["root_translation"][f]);
  std::copy(t.begin(), t.end(), root.begin());
  Frame out;
  out.joints.resize(J * 3);
  out.vertices.resize(set.size() * 3);
  body::forward_kinematics<double>(
      nn::View<double>(global.data(), {1, J, 3, 3}), nn::View<double>(out.joints.data(), {1, J, 3}),
      nn::CView<double>(local.data(), {1, J, 3, 3}), nn::CView<double>(root.data(), {1, 3}),
      nn::CView<float>(builtin().rest_joints.data(), {J, 3}));
  nn::Arena arena(1 << 20);
  body::skin_forward<double>(nn::View<double>(out.vertices.data(), {1, set.size(), 3}), {}, set,
                             nn::CView<double>(global.data(), {1, J, 3, 3}),
                             nn::CView<double>(out.joints.data(), {1, J, 3}), {}, arena);
  return out;
}

void check_demo(const std::string& object, const std::string& hand) {
  SCOPED_TRACE(object + ", " + hand + " hand");
  const std::string dir = work_dir("demo_" + object + "_" + hand);
  const std::string glb = dir + "/" + object + ".glb", js = dir + "/" + object + ".json";
  const CommandResult r = demo("--object " + object + " --hand " + hand + " --out " + glb + " --json " + js);
  ASSERT_EQ(r.code, 0) << r.out;
  const json printed = json::parse(r.out);

  const CommandResult v = run_node("validate_glb.mjs", glb);
  ASSERT_EQ(v.code, 0) << v.out;
  const json report = json::parse(v.out);
  EXPECT_EQ(report["errors"], 0) << v.out;
  EXPECT_EQ(report["info"]["animationCount"], 1);

  std::ifstream in(js);
  const json j = json::parse(in);
  for (const char* key :
       {"format", "version", "fps", "frames", "coordinates", "body", "root_translation", "joint_rotations",
        "joint_positions", "object", "contacts", "metrics", "provenance"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["format"], "hoidini-animation");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["body"]["model"], "builtin");
  EXPECT_EQ(j["body"]["joints"].size(), 52u);
  EXPECT_EQ(j["object"]["mesh"], object);
  EXPECT_EQ(j["metrics"], printed) << "the command prints the metrics it stores";
  EXPECT_EQ(j["provenance"]["hand"], hand);
  const int64_t F = j["frames"].get<int64_t>();
  const double fps = j["fps"].get<double>();
  EXPECT_EQ(fps, 20);
  EXPECT_GE(F / fps, 5.0);
  EXPECT_LE(F / fps, 6.5);
  for (const char* key : {"root_translation", "joint_positions"}) EXPECT_EQ(j[key].size(), size_t(F)) << key;
  EXPECT_EQ(j["joint_rotations"]["quaternion"][0].size(), 52u);
  EXPECT_EQ(j["joint_rotations"]["axis_angle"][F - 1].size(), 52u);
  EXPECT_EQ(j["object"]["translation"].size(), size_t(F));
  EXPECT_EQ(j["contacts"]["on"].size(), size_t(F));
  EXPECT_EQ(j["contacts"]["object_points"][0].size(), 60u);

  // The object: back where it started, lifted at least 20 cm on the way.
  const json& ot = j["object"]["translation"];
  const V3 start = at(ot[0]);
  double top = 0;
  for (int64_t f = 0; f < F; ++f) top = std::max(top, at(ot[f])[2] - start[2]);
  EXPECT_GE(top, 0.20) << "lifted";
  EXPECT_LT(dist(at(ot[F - 1]), start), 1e-3) << "put back";
  const auto r0 = matrix(j["object"]["quaternion"][0]), r1 = matrix(j["object"]["quaternion"][F - 1]);
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(r0[i], r1[i], 1e-3) << "turned back";

  // The held frames: the grasping hand's active anchors on the object, nothing of the hand inside.
  const body::BodyModel& m = builtin();
  const bool right = hand == "right";
  const std::vector<int32_t>& hand_ids = m.parts.at(right ? body::Part::RightHand : body::Part::LeftHand);
  // The anchors as a viewer finds them: the JSON's vertex ids, posed by skinning.
  std::vector<int32_t> ids = j["contacts"]["anchor_vertices"].get<std::vector<int32_t>>();
  EXPECT_EQ(ids, std::vector<int32_t>(m.anchors.begin(), m.anchors.end())) << "contacts.anchor_vertices";
  ids.insert(ids.end(), hand_ids.begin(), hand_ids.end());
  const body::SkinSet set(m, ids);
  const geometry::Scene scene(
      geometry::load_mesh(std::string(HOIDINI_ASSETS_DIR) + "/objects/" + object + ".ply").mesh);
  int64_t held = 0;
  double worst_contact = 0, deepest = 0, slide = 0;
  const Frame first = pose_frame(j, 0, set);
  for (int64_t f = 0; f < F; ++f) {
    const json& on = j["contacts"]["on"][f];
    const Frame fr = pose_frame(j, f, set);
    for (int k : {7, 8, body::kLeftFoot, body::kRightFoot}) {
      const V3 a{fr.joints[3 * k], fr.joints[3 * k + 1], fr.joints[3 * k + 2]};
      slide =
          std::max(slide, dist(a, {first.joints[3 * k], first.joints[3 * k + 1], first.joints[3 * k + 2]}));
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(j["joint_positions"][f][k][c].get<double>(), a[c], 1e-4);
    }
    const auto rot = matrix(j["object"]["quaternion"][f]);
    const V3 t = at(ot[f]);
    auto sd = [&](const V3& world) {
      const V3 q = unrigid(rot, t, world);
      return double(scene.signed_distance({float(q[0]), float(q[1]), float(q[2])}));
    };
    // Never into the object: reaching, holding or letting go.
    for (size_t k = 60; k < ids.size(); ++k)
      deepest = std::min(deepest, sd({fr.vertices[3 * k], fr.vertices[3 * k + 1], fr.vertices[3 * k + 2]}));
    int active = 0;
    for (int a = 0; a < 60; ++a) active += on[a].get<int>();
    if (active == 0) continue;
    ++held;
    for (int a = 0; a < 60; ++a) {
      if (!on[a].get<int>()) continue;
      EXPECT_EQ(a >= 30, right) << "anchor " << a << " is not on the grasping hand";
      const V3 p{fr.vertices[3 * a], fr.vertices[3 * a + 1], fr.vertices[3 * a + 2]};
      worst_contact = std::max(worst_contact, std::abs(sd(p)));
      const V3 c = rigid(rot, t, at(j["contacts"]["object_points"][f][a]));
      worst_contact = std::max(worst_contact, dist(c, p));
    }
  }
  std::printf(
      "[ measured ] %s, %s hand: lifted %.1f mm, back within %.3f mm, %lld held frames, contact anchors "
      "within %.1f mm, deepest hand vertex %.2f mm inside, feet moved %.3f mm\n",
      object.c_str(), hand.c_str(), top * 1e3, dist(at(ot[F - 1]), start) * 1e3, static_cast<long long>(held),
      worst_contact * 1e3, std::max(0.0, -deepest) * 1e3, slide * 1e3);
  EXPECT_GE(held, 20) << "frames with contacts";
  EXPECT_LE(worst_contact, 0.005) << "a contact anchor is " << worst_contact * 1e3 << " mm from the object";
  EXPECT_GT(deepest, -0.002) << "a hand vertex is " << -deepest * 1e3 << " mm inside the object";
  EXPECT_LT(slide, 1e-3) << "the feet moved " << slide * 1e3 << " mm";
  // three.js plays the held pose as we pose it (hand vertices and anchors, frame F / 2).
  const int64_t mid = F / 2;
  std::vector<double> local(body::kJoints * 9);
  for (int k = 0; k < body::kJoints; ++k) {
    const auto r = matrix(j["joint_rotations"]["quaternion"][mid][k]);
    std::copy(r.begin(), r.end(), local.begin() + 9 * k);
  }
  const V3 root = at(j["root_translation"][mid]);
  std::vector<int32_t> sample(ids.begin(), ids.begin() + 60);
  for (size_t k = 60; k < ids.size(); k += 25) sample.push_back(ids[k]);
  const double skin_error = three_js_skinning_error(glb, m, local, root.data(), mid / fps, sample);
  EXPECT_LT(skin_error, 1e-4) << "three.js skins the held pose " << skin_error * 1e3 << " mm away from ours";
  int on_first = 0;
  for (int a = 0; a < 60; ++a) on_first += j["contacts"]["on"][0][a].get<int>();
  EXPECT_EQ(on_first, 0) << "no contact before the reach";
}

TEST(Demo, MugRightHand) {
  check_demo("mug", "right");
}
TEST(Demo, BottleRightHand) {
  check_demo("bottle", "right");
}
TEST(Demo, CanLeftHand) {
  check_demo("can", "left");
}

TEST(Demo, FrameCountIsHonoured) {
  const std::string dir = work_dir("demo_frames");
  const CommandResult r =
      demo("--object box --frames 60 --out " + dir + "/box.glb --json " + dir + "/box.json");
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(dir + "/box.json");
  EXPECT_EQ(json::parse(in)["frames"], 60);
}

TEST(Demo, BadArgumentsFailWithOneLineAndNoFile) {
  const std::string dir = work_dir("demo_bad");
  const std::string glb = dir + "/x.glb", js = dir + "/x.json";
  auto one_line = [](const CommandResult& r) { return std::count(r.out.begin(), r.out.end(), '\n') == 1; };
  struct Case {
    std::string args, says;
  };
  const Case cases[] = {
      {"--object teapot --out " + glb, "unknown object 'teapot' (available: mug, bottle"},
      {"--object mug --out /nonexistent/dir/x.glb", "/nonexistent/dir/x.glb: cannot write"},
      {"--object mug --out " + glb + " --json /nonexistent/dir/x.json",
       "/nonexistent/dir/x.json: cannot write"},
      {"--object mug --out " + glb + " --frames 12x", "--frames must be an integer"},
      {"--object mug --out " + glb + " --frames 5", "--frames must be in [40, 2000], got 5"},
      {"--object mug --out " + glb + " --frames -100", "--frames must be in [40, 2000], got -100"},
      {"--object mug --out " + glb + " --hand middle", "--hand must be left or right"},
      {"--object mug", "--out FILE.glb are required"},
      {"--object mug --out " + glb + " --speed 2", "unknown option '--speed'"},
      {"--object mug --out " + glb + " --json " + glb, "name the same file"},
      {"--object mug --out " + dir, "is a directory"},
  };
  for (const Case& c : cases) {
    const CommandResult r = demo(c.args);
    EXPECT_NE(r.code, 0) << c.args;
    EXPECT_NE(r.out.find(c.says), std::string::npos) << c.args << " -> " << r.out;
    EXPECT_TRUE(one_line(r)) << c.args << " -> " << r.out;
    EXPECT_FALSE(fs::exists(glb)) << c.args;
    EXPECT_FALSE(fs::exists(js)) << c.args;
    for (const auto& e : fs::directory_iterator(dir)) ADD_FAILURE() << c.args << " left " << e.path();
  }
}

}  // namespace
}  // namespace hoidini::test
