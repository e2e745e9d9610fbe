// The real `hoidini generate` binary with a tiny random-weight model (the shipped one is tested in
// test_embedded_model.cpp): files per sample that pass the Khronos glTF-Validator and follow docs/animation-json.md,
// the start state at the head of every sample, the model hash in the provenance, a scene file,
// byte-identical reruns, and one-line errors with a non-zero exit that leave no sample file.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

#include "support/commands.h"
#include "support/generate_fixture.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

std::string fresh_dir(const std::string& name) { return test::fresh_dir("generate", name); }

// The tiny model, written once per test.
const std::string& model_path() {
  static const std::string path = [] {
    const std::string p = fresh_dir("model") + "/tiny.safetensors";
    write_tiny_model(p, 7);
    return p;
  }();
  return path;
}

CommandResult generate(const std::string& args, const std::string& env = "") {
  return run_command(env + " " + std::string(HOIDINI_CLI) + " generate " + args);
}
// The tiny model; plain sampling unless the test asks for a mode (DNO is tested in test_dno_modes).
std::string with_model(const std::string& args) {
  const bool mode = args.find("--mode") != std::string::npos || args.find("--dno-steps") != std::string::npos;
  return "--model " + model_path() + (mode ? " " : " --mode inference_only ") + args;
}

TEST(Generate, WritesValidSamplesStartingAtTheStartState) {
  const std::string dir = fresh_dir("ok") + "/out";  // made by the command
  const CommandResult r = generate(with_model(
      "--prompt 'a person lifts the mug' --object mug --frames 120 --samples 2 --seed 3 --out " + dir));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("100%"), std::string::npos) << "progress bar: " << r.out;
  EXPECT_EQ(files_in(dir), (std::vector<std::string>{"losses.csv", "run.json", "sample_0.glb", "sample_0.json",
                                                     "sample_1.glb", "sample_1.json"}));

  const CommandResult v = run_node("validate_glb.mjs", dir + "/sample_0.glb");
  ASSERT_EQ(v.code, 0) << v.out;
  EXPECT_EQ(json::parse(v.out)["errors"], 0) << v.out;

  const std::string hex = fnv1a64_of_file(model_path());

  json s[2];
  for (int k = 0; k < 2; ++k) {
    s[k] = json::parse(read_all(dir + "/sample_" + std::to_string(k) + ".json"));
    const json& j = s[k];
    EXPECT_EQ(j["format"], "hoidini-animation");
    EXPECT_EQ(j["fps"], 20);
    ASSERT_EQ(j["frames"], 120);
    EXPECT_EQ(j["root_translation"].size(), 120u);
    EXPECT_EQ(j["joint_rotations"]["quaternion"][119].size(), 52u);
    EXPECT_EQ(j["object"]["translation"].size(), 120u);
    EXPECT_EQ(j["contacts"]["on"].size(), 120u);
    const json& p = j["provenance"];
    EXPECT_EQ(p["model"]["fnv1a64"], hex);
    EXPECT_EQ(p["seed"], 3);
    EXPECT_EQ(p["sample"], k);
    EXPECT_EQ(p["request"]["prompt"], "a person lifts the mug");
    EXPECT_EQ(p["sampler"]["segments"], 2) << "120 frames = 15 + 2 segments of 100, cut";
    EXPECT_EQ(p["root_transforms"].size(), 2u);
    EXPECT_EQ(p["dno"]["mode"], "inference_only");
    EXPECT_EQ(p["goals_applied"], false);
    for (const char* m : {"goal_error_cm", "foot_skate_cm", "jitter", "object_travel_m"})
      EXPECT_TRUE(j["metrics"][m].is_number()) << m;
    // The contact figures: numbers with an interaction, absent (null) without (a random model's hand
    // rarely reaches the object).
    const bool interaction = j["metrics"]["interaction"].get<bool>();
    for (const char* m : {"penetration_mm", "floating_mm", "contact_distance_mm", "anchor_surface_mm"})
      EXPECT_EQ(j["metrics"][m].is_number(), interaction) << m;
    EXPECT_TRUE(j["metrics"]["plausibility"]["passed"].is_boolean());
    EXPECT_FALSE(j["metrics"].contains("prompt_checks")) << "no labels, no prompt checks";
    // The 15-frame start: the body standing still above the origin, the object resting on the
    // canonical table (top at 0.75 m), before the model's frames.
    const auto& rt = j["root_translation"];
    for (int f = 0; f < 15; ++f)
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(rt[f][c].get<double>(), rt[0][c].get<double>(), 1e-5) << f;
    EXPECT_NEAR(rt[0][0].get<double>(), 0, 1e-4);
    EXPECT_NEAR(rt[0][1].get<double>(), 0, 1e-4);
    const double oz = j["object"]["translation"][0][2].get<double>();
    EXPECT_GE(oz, 0.75 - 1e-6);
    EXPECT_LT(oz, 0.9);
  }
  EXPECT_NE(s[0]["root_translation"][60], s[1]["root_translation"][60]) << "samples differ";
  EXPECT_EQ(s[0]["root_translation"][0], s[1]["root_translation"][0]) << "same start";
}

TEST(Generate, SameInputsGiveIdenticalFiles) {
  const std::string a = fresh_dir("a"), b = fresh_dir("b"), c = fresh_dir("c");
  // With both DNO phases and phase 3 (a few steps: the optimisations must be deterministic too).
  const std::string job =
      "--prompt 'the person drinks from a cup' --object mug --dno-steps 3,3 --grasp-refine 5 ";
  ASSERT_EQ(generate(with_model(job + "--seed 11 --out " + a)).code, 0);
  ASSERT_EQ(generate(with_model(job + "--seed 11 --out " + b)).code, 0);
  ASSERT_EQ(generate(with_model(job + "--seed 12 --out " + c)).code, 0);
  EXPECT_EQ(json::parse(read_all(a + "/sample_0.json"))["provenance"]["dno"]["phase3"]["steps"], 5);
  for (const char* f : {"sample_0.json", "sample_0.glb", "losses.csv"}) {
    EXPECT_EQ(read_all(a + "/" + f), read_all(b + "/" + f)) << f;
    EXPECT_NE(read_all(a + "/" + f), read_all(c + "/" + f)) << f << ": another seed";
  }
}

// A prompt that puts the object down releases it (the release term reads the plan's release mask):
// the same bytes too, and at a length shorter than the model's window, where a segment runs past the
// plan's frames (a read past the mask there once made every run differ). The shipped model: its
// window is longer than 60 frames.
TEST(Generate, AReleaseGivesIdenticalFilesAtAShortLength) {
  const std::string a = fresh_dir("release_a"), b = fresh_dir("release_b");
  const std::string job = "--prompt 'lift the mug and put it down' --object mug --frames 60 --dno-steps 10,10 "
                          "--grasp-refine 5 --seed 1 --out ";
  ASSERT_EQ(generate(job + a).code, 0);
  ASSERT_EQ(generate(job + b).code, 0);
  EXPECT_GE(json::parse(read_all(a + "/sample_0.json"))["provenance"]["dno"]["release_from"].get<int>(), 0);
  for (const char* f : {"sample_0.json", "sample_0.glb", "losses.csv"})
    EXPECT_EQ(read_all(a + "/" + f), read_all(b + "/" + f)) << f;
}

TEST(Generate, ARerunLeavesOnlyItsOwnSamples) {
  const std::string dir = fresh_dir("rerun");
  const std::string args = with_model("--prompt 'a person lifts the mug' --object mug --frames 40 --out " + dir);
  ASSERT_EQ(generate(args + " --samples 3 --seed 1").code, 0);
  std::ofstream(dir + "/notes.txt") << "the user's own file\n";
  std::ofstream(dir + "/sample_0_phase0.json") << "{}\n";  // as from an earlier --keep-phases run
  ASSERT_EQ(generate(args + " --samples 1 --seed 2").code, 0);
  EXPECT_EQ(files_in(dir), (std::vector<std::string>{"losses.csv", "notes.txt", "run.json", "sample_0.glb",
                                                     "sample_0.json"}));
  EXPECT_EQ(json::parse(read_all(dir + "/sample_0.json"))["provenance"]["seed"], 2);
}

TEST(Generate, SceneFileAndTableHeight) {
  const std::string dir = fresh_dir("scene");
  const std::string scene = dir + "/scene.json";
  std::ofstream(scene) << R"({"table": {"center": [0.1, 0.8], "size": [0.8, 0.5], "height": 0.7},
                             "object": {"on_table": [-0.1, 0.7], "yaw_deg": 30},
                             "start": {"position": [0.2, 0.1], "yaw_deg": 10}})";
  ASSERT_EQ(generate(with_model("--prompt 'a person lifts the mug' --object box --scene " + scene +
                                " --out " + dir + "/a"))
                .code,
            0);
  const json j = json::parse(read_all(dir + "/a/sample_0.json"));
  const auto& o = j["object"]["translation"][0];
  const json& sc = j["provenance"]["scene"];
  EXPECT_NEAR(j["root_translation"][0][0].get<double>(), 0.2, 1e-4);
  EXPECT_NEAR(j["root_translation"][0][1].get<double>(), 0.1, 1e-4);
  EXPECT_NEAR(sc["table"]["corners"][0][2].get<double>(), 0.7, 1e-9);
  EXPECT_GE(o[2].get<double>(), 0.7 - 1e-6) << "on the top, not in it";
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(o[c].get<double>(), sc["object"]["translation"][c].get<double>(), 1e-5);
  // --table-height replaces the file's height; the object still rests on the top.
  ASSERT_EQ(generate(with_model("--prompt 'a person lifts the mug' --object box --scene " + scene +
                                " --table-height 0.9 --out " + dir + "/b"))
                .code,
            0);
  const json k = json::parse(read_all(dir + "/b/sample_0.json"));
  EXPECT_NEAR(k["object"]["translation"][0][2].get<double>() - o[2].get<double>(), 0.2, 1e-5);
}

TEST(Generate, CtrlCCancelsTheJobAndWritesNothing) {
  const std::string dir = fresh_dir("sigint") + "/out";
  // --foreground: one SIGINT, to the command alone. Without it timeout also signals its process group,
  // so a second SIGINT can land after the first has restored the default action (a flake under load).
  const CommandResult r = run_command("timeout --foreground --preserve-status -s INT 4 " + std::string(HOIDINI_CLI) +
                                      " generate " +
                                      with_model("--prompt 'a person lifts the mug' --object mug --mode hoidini "
                                                 "--dno-steps 5000,5000 --out " + dir));
  EXPECT_EQ(r.code, 130) << r.out;
  EXPECT_NE(r.out.find("hoidini generate: cancelled; nothing was written\n"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir));
}

// A mesh file in millimetres: read as millimetres (said on stderr and in the JSON), the outputs in
// metres, and the file named without its folder.
TEST(Generate, AMillimetreMeshIsScaledAndSaysSo) {
  const std::string dir = fresh_dir("units");
  std::ofstream obj(dir + "/box_mm.obj");
  for (int i = 0; i < 8; ++i) obj << "v " << (i & 1 ? 40 : -40) << " " << (i & 2 ? 40 : -40) << " " << (i & 4 ? 90 : 0) << "\n";
  obj << "f 1 3 4\nf 1 4 2\nf 5 6 8\nf 5 8 7\nf 1 2 6\nf 1 6 5\nf 3 7 8\nf 3 8 4\nf 1 5 7\nf 1 7 3\nf 2 4 8\nf 2 8 6\n";
  obj.close();
  const CommandResult r = generate(with_model("--prompt 'a person lifts the box' --object " + dir +
                                              "/box_mm.obj --frames 20 --out " + dir + "/out"));
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("hoidini generate: warning: object box_mm.obj: bounding-box diagonal"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("read as millimetres (scale 0.001)"), std::string::npos) << r.out;
  const json j = json::parse(read_all(dir + "/out/sample_0.json"));
  EXPECT_EQ(j["object"]["mesh"], "box_mm.obj");
  EXPECT_EQ(j["object"]["mesh_units"], "millimetres");
  EXPECT_EQ(j["object"]["mesh_scale"], 0.001);
  EXPECT_EQ(j["provenance"]["request"]["object"]["mesh"]["name"], "box_mm.obj");
  EXPECT_EQ(read_all(dir + "/out/sample_0.json").find(dir), std::string::npos) << "no folder in the sample";
  EXPECT_EQ(read_all(dir + "/out/sample_0.glb").find(dir), std::string::npos) << "no folder in the GLB";
  EXPECT_NEAR(j["object"]["translation"][0][2].get<double>(), 0.75, 1e-3) << "resting on the table, in metres";
  // Said to be metres, it is refused (90 m tall).
  const CommandResult m = generate(with_model("--prompt 'a person lifts the box' --object " + dir +
                                              "/box_mm.obj --units metres --frames 20 --out " + dir + "/m"));
  EXPECT_EQ(m.code, 1) << m.out;
  EXPECT_NE(m.out.find("box_mm.obj': bounding-box diagonal 144.568 m (as metres) is implausible"), std::string::npos) << m.out;
}

// One line on stderr, a non-zero exit, no sample file.
void expect_refused(const std::string& args, const std::string& message, const std::string& env = "") {
  SCOPED_TRACE(args);
  const std::string dir = fresh_dir("err");
  const CommandResult r = generate(args + " --out " + dir, env);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find(message), std::string::npos) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  EXPECT_TRUE(files_in(dir).empty()) << "left behind: " << files_in(dir).size();
}

TEST(Generate, BadRequestsFailWithOneLineAndNoFiles) {
  const std::string p = "--prompt 'a person lifts the mug' ";
  expect_refused(with_model(p + "--object mug --frames ten"), "--frames must be an integer");
  expect_refused(with_model(p + "--object mug --frames 15"), "--frames leaves no frame to generate");
  expect_refused(with_model(p + "--object mug --frames 0"), "--frames must be in [1, 4000], got 0");
  expect_refused(with_model(p + "--object mug --samples 0"), "--samples must be in [1, 16], got 0");
  expect_refused(with_model(p + "--object teapot_of_doom"), "--object is not a library object ('teapot_of_doom'");
  const std::string bad_mesh = fresh_dir("mesh") + "/broken.obj";
  std::ofstream(bad_mesh) << "this is not a mesh\n";
  expect_refused(with_model(p + "--object " + bad_mesh), "broken.obj");
  expect_refused(with_model(p + "--object /nonexistent/cup.ply"), "/nonexistent/cup.ply");
  expect_refused(with_model(p + "--object mug --goal 40:0.1,0.2"), "--goal '40:0.1,0.2' needs 3 comma-separated numbers");
  expect_refused(with_model(p + "--object mug --goal 40:0.1,0.2,0.9:0,0,0,0"),
                 "--goal '40:0.1,0.2,0.9:0,0,0,0': quaternion must be a finite non-zero quaternion");
  expect_refused(with_model(p + "--object mug --goal 500:0.1,0.2,0.9"),
                 "--goal '500:0.1,0.2,0.9': frame is outside the output's frames [0, 115), got 500");
  expect_refused(with_model(p + "--object mug --goal 5:0.1,0.2,0.9"),
                 "--goal '5:0.1,0.2,0.9': frame lies in the model's 15-frame start");
  expect_refused(with_model(p + "--object mug --mode fastest"), "--mode must be one of hoidini, inference_only,");
  expect_refused(with_model(p + "--object mug --dno-steps 10"), "--dno-steps must be two integers P1,P2, got '10'");
  expect_refused(with_model(p + "--object mug --dno-steps 0,10"), "--dno-steps P1 must be in [1, 5000], got 0");
  expect_refused(with_model(p + "--object mug --dno-lr 0.3,-1"), "--dno-lr L2 must be in (0, 10], got -1");
  expect_refused(with_model(p + "--object mug --cg-scale x"), "--cg-scale must be a number");
  expect_refused(with_model(p + "--object mug --contact-refit -5"), "--contact-refit must be in [0, 5000], got -5");
  expect_refused(with_model(p + "--object mug --contact-refit often"), "--contact-refit must be an integer");
  expect_refused(with_model(p + "--object mug --grasp-refine 5001"), "--grasp-refine must be in [0, 5000], got 5001");
  expect_refused(with_model(p + "--object mug --grasp-refine some"), "--grasp-refine must be an integer");
  expect_refused(with_model(p + "--object mug --table-height 3"), "--table-height must be in [0.3, 1.5] m, got 3");
  expect_refused(with_model(p + "--object mug --scene /nonexistent/scene.json"), "/nonexistent/scene.json");
  // A scene file's mistakes in its own keys.
  const std::string scene = fresh_dir("scene") + "/two.json";
  std::ofstream(scene) << R"({"object": {"translation": [0, 0.6, 0.8], "on_table": [0, 0.6]}, "table": {"heigth": 1}})";
  expect_refused(with_model(p + "--object mug --scene " + scene), scene + ": table.heigth is not a known field");
  std::ofstream(scene) << R"({"object": {"translation": [0, 0.6, 0.8], "on_table": [0, 0.6]}})";
  expect_refused(with_model(p + "--object mug --scene " + scene),
                 scene + ": object must give exactly one of 'translation' (with 'quaternion') and 'on_table' (with 'yaw_deg')");
  std::ofstream(scene) << R"({"start": {"position": [0, 0.6]}})";
  expect_refused(with_model(p + "--object mug --scene " + scene), scene + ": start.position (0, 0.6) is under the table");
  expect_refused(with_model(p + "--object mug --bogus 1"), "unknown option '--bogus'");
  expect_refused(p + "--object mug --model /nonexistent/m.safetensors",
                 "no model file at /nonexistent/m.safetensors");
  expect_refused(p + "--object mug", "no model file at /nonexistent/env.safetensors",
                 "HOIDINI_MODEL=/nonexistent/env.safetensors");
  expect_refused("--object mug", "--prompt TEXT");
  expect_refused(with_model(p + "--object mug --units feet"), "--units must be auto, metres, centimetres or millimetres");
  expect_refused(with_model(p + "--object mug --threads -1"), "--threads must be in [0, 256], got -1");
  expect_refused(with_model(p + "--object mug --frames 0 --samples 0"),
                 "--frames must be in [1, 4000], got 0; --samples must be in [1, 16], got 0");
}

}  // namespace
}  // namespace hoidini::test
