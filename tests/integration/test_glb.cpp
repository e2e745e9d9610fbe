// The GLB we write, checked by the tools a user's viewer stands for: the Khronos glTF-Validator must
// report no errors or warnings, and three.js (both pinned in tests/js) must skin the body to the
// positions our own linear blend skinning computes, and place the object where we put it.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>
#include <nlohmann/json.hpp>

#include "animation_json.h"
#include "body/builtin_body.h"
#include "body/kinematics.h"
#include "body/rotations.h"
#include "body/skinning.h"
#include "geometry/mesh_io.h"
#include "glb_writer.h"
#include "support/commands.h"
#include "support/errors.h"
#include "support/twin.h"
#include "support/assets.h"
#include "support/textured_box.h"

namespace hoidini::test {
namespace {

// A 12-frame animation of the built-in body: every joint turning smoothly about its own axis, the
// pelvis walking forward, the object rising and turning.
api::Animation make_animation() {
  api::Animation a;
  a.frames = 12;
  const int64_t F = a.frames, J = body::kJoints;
  std::vector<float> pose(F * J * 3);
  for (int64_t f = 0; f < F; ++f)
    for (int64_t j = 0; j < J; ++j)
      for (int c = 0; c < 3; ++c)
        pose[(f * J + j) * 3 + c] = 0.25f * std::sin(0.3f * f + 0.7f * j + 1.9f * c) * (j == 0 ? 0.5f : 1.f);
  a.local_rotations.resize(F * J * 9);
  body::pose_to_local_rotations<float>(nn::View<float>(a.local_rotations.data(), {F, J, 3, 3}),
                                       nn::CView<float>(pose.data(), {F, J, 3}));
  a.root_translation.resize(F * 3);
  for (int64_t f = 0; f < F; ++f) {
    a.root_translation[f * 3 + 0] = 0.01f * f;
    a.root_translation[f * 3 + 1] = 0.05f * f;
    a.root_translation[f * 3 + 2] = 0.95f;
  }
  a.object_name = "mug";
  a.object_translation.resize(F * 3);
  a.object_rotation.resize(F * 9);
  for (int64_t f = 0; f < F; ++f) {
    const float t[3] = {0.1f, 0.45f, 0.75f + 0.02f * f};
    std::copy(t, t + 3, a.object_translation.begin() + f * 3);
    const float aa[3] = {0.f, 0.f, 0.2f * f};
    body::axis_angle_to_matrix<float>(a.object_rotation.data() + f * 9, aa);
  }
  return a;
}

TEST(Glb, ValidatesAndThreeJsSkinsLikeOurLbs) {
  const body::BodyModel& body = builtin_body();
  api::Animation anim = make_animation();
  const int64_t F = anim.frames, J = body::kJoints;
  std::vector<float> global(F * J * 9);
  anim.joint_positions.resize(F * J * 3);
  body::forward_kinematics<float>(nn::View<float>(global.data(), {F, J, 3, 3}),
                                  nn::View<float>(anim.joint_positions.data(), {F, J, 3}),
                                  nn::CView<float>(anim.local_rotations.data(), {F, J, 3, 3}),
                                  nn::CView<float>(anim.root_translation.data(), {F, 3}),
                                  nn::CView<float>(body.rest_joints.data(), {J, 3}));
  const geometry::Mesh mug = geometry::load_mesh(std::string(HOIDINI_ASSETS_DIR) + "/objects/mug.ply").mesh;
  const std::string path = work_dir("glb") + "/anim.glb";
  api::write_glb(path, body, anim, &mug);

  const CommandResult v = run_node("validate_glb.mjs", path);
  ASSERT_EQ(v.code, 0) << v.out;
  const auto r = nlohmann::json::parse(v.out);
  EXPECT_EQ(r["errors"], 0) << v.out;
  EXPECT_EQ(r["warnings"], 0) << v.out;
  EXPECT_TRUE(r["info"]["hasSkins"].get<bool>());
  EXPECT_EQ(r["info"]["animationCount"], 1);
  EXPECT_LE(r["info"]["maxInfluences"].get<int>(), 4);

  // three.js plays frame 7 as our skinning poses it.
  std::vector<int32_t> ids;
  for (int64_t v = 0; v < body.num_vertices(); v += body.num_vertices() / 40)
    ids.push_back(static_cast<int32_t>(v));
  ids.insert(ids.end(), body.anchors.begin(), body.anchors.begin() + 5);
  const int64_t f = 7;
  const std::vector<double> local(anim.local_rotations.begin() + f * J * 9,
                                  anim.local_rotations.begin() + (f + 1) * J * 9);
  const double root[3] = {anim.root_translation[f * 3], anim.root_translation[f * 3 + 1],
                          anim.root_translation[f * 3 + 2]};
  const double worst = three_js_skinning_error(path, body, local, root, f / anim.fps, ids);
  EXPECT_LT(worst, 1e-4) << "three.js skinning differs from ours by " << worst << " m";

  // ... and puts the object where we put it.
  const std::string three =
      run_node("skin_positions.mjs", path + " " + std::to_string(f / anim.fps) + " 0").out;
  const auto t = nlohmann::json::parse(three);
  const float* o = anim.object_translation.data() + f * 3;
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(t["objectPosition"][c].get<double>(),
                geometry::kGltfFrame[3 * c] * o[0] + geometry::kGltfFrame[3 * c + 1] * o[1] +
                    geometry::kGltfFrame[3 * c + 2] * o[2],
                1e-5);
}

// A textured object keeps its look: the GLB embeds the file's PNG as it is and maps it with the
// file's texture coordinates (validated), and reading that GLB back gives the same image and the same
// texture coordinates on the object's part.
TEST(Glb, ATexturedObjectKeepsItsTexture) {
  const body::BodyModel& body = builtin_body();
  api::Animation anim = make_animation();
  anim.joint_positions.assign(anim.frames * body::kJoints * 3, 0.f);
  const geometry::LoadedMesh box = geometry::load_mesh(write_textured_box(work_dir("glb_textured")));
  ASSERT_FALSE(box.appearance.empty());
  const std::vector<uint8_t> bytes = api::encode_glb(body, anim, &box.mesh, {}, &box.appearance);
  const std::string path = work_dir("glb_textured") + "/anim.glb";
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  const CommandResult v = run_node("validate_glb.mjs", path);
  ASSERT_EQ(v.code, 0) << v.out;
  const auto r = nlohmann::json::parse(v.out);
  EXPECT_EQ(r["errors"], 0) << v.out;
  EXPECT_EQ(r["warnings"], 0) << v.out;
  EXPECT_EQ(r["infos"], 0) << v.out;  // no unused material
  EXPECT_TRUE(r["info"]["hasTextures"].get<bool>());

  const geometry::LoadedMesh back = geometry::load_mesh_from_memory(bytes.data(), bytes.size(), "glb");
  ASSERT_EQ(back.appearance.images.size(), 1u);
  EXPECT_EQ(back.appearance.images[0].bytes, checker_png());
  std::multiset<std::pair<float, float>> written, read;
  const geometry::TexturedPart& w = box.appearance.parts.at(0);
  for (size_t k = 0; k < w.uv.size(); k += 2) written.insert({w.uv[k], w.uv[k + 1]});
  for (const geometry::TexturedPart& p : back.appearance.parts)
    if (p.image == 0)
      for (size_t k = 0; k < p.uv.size(); k += 2) read.insert({p.uv[k], p.uv[k + 1]});
  EXPECT_EQ(read, written);
  // Without the look, the same object is the plain mesh of before: no texture at all.
  const std::vector<uint8_t> plain = api::encode_glb(body, anim, &box.mesh);
  EXPECT_TRUE(geometry::load_mesh_from_memory(plain.data(), plain.size(), "glb").appearance.empty());
}

TEST(Glb, ErrorsInsteadOfInvalidFiles) {
  const body::BodyModel& body = builtin_body();
  api::Animation anim = make_animation();
  anim.joint_positions.assign(anim.frames * body::kJoints * 3, 0.f);
  const std::string dir = work_dir("glb");
  EXPECT_TRUE(
      contains(error_of([&] { api::write_glb(dir + "/x.glb", body, anim, nullptr); }), "no object mesh"));
  anim.local_rotations[4] = 3.f;
  EXPECT_TRUE(contains(error_of([&] { api::encode_glb(body, anim, nullptr); }), "not orthonormal"));
  anim = make_animation();
  anim.joint_positions.assign(anim.frames * body::kJoints * 3, 0.f);
  anim.object_translation.clear();
  anim.object_rotation.clear();
  EXPECT_TRUE(contains(error_of([&] { api::write_glb("/nonexistent/dir/x.glb", body, anim, nullptr); }),
                       "/nonexistent/dir/x.glb: cannot open"));
}

TEST(AnimationJson, FollowsTheDocumentedSchema) {
  api::Animation anim = make_animation();
  anim.joint_positions.assign(anim.frames * body::kJoints * 3, 0.5f);
  anim.contact.assign(anim.frames * body::kAnchors, 0);
  anim.contact[3] = 1;
  anim.contact_points.assign(anim.frames * body::kAnchors * 3, 0.01f);
  const auto j = api::animation_to_json(anim, "builtin", {{"floating_mm", 1.5}}, {{"seed", 3}});
  EXPECT_EQ(j["format"], "hoidini-animation");
  EXPECT_EQ(j["frames"], anim.frames);
  EXPECT_EQ(j["body"]["joints"].size(), 52u);
  EXPECT_EQ(j["body"]["parents"][13], 9);
  EXPECT_EQ(j["joint_rotations"]["quaternion"].size(), static_cast<size_t>(anim.frames));
  EXPECT_EQ(j["joint_rotations"]["quaternion"][0].size(), 52u);
  EXPECT_EQ(j["joint_rotations"]["axis_angle"][0][5].size(), 3u);
  EXPECT_EQ(j["object"]["mesh"], "mug");
  EXPECT_EQ(j["contacts"]["on"][0][3], 1);
  EXPECT_EQ(j["metrics"]["floating_mm"], 1.5);
  // Axis-angle and quaternion agree: |aa| = 2 atan2(|xyz|, w).
  const auto& q = j["joint_rotations"]["quaternion"][4][10];
  const auto& aa = j["joint_rotations"]["axis_angle"][4][10];
  const double vn = std::hypot(q[0].get<double>(), q[1].get<double>(), q[2].get<double>());
  EXPECT_NEAR(std::hypot(aa[0].get<double>(), aa[1].get<double>(), aa[2].get<double>()),
              2 * std::atan2(vn, q[3].get<double>()), 1e-5);
  EXPECT_EQ(api::animation_to_json(anim, "builtin").dump(), api::animation_to_json(anim, "builtin").dump());
}

}  // namespace
}  // namespace hoidini::test
