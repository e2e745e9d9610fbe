// The job layer's values (api/): every field violation of a generation request, its JSON form
// (lowerCamelCase, proto3 int64 strings, a mesh inline as base64 or by id), the scene's two key
// styles, base64 and UTF-8, the data paths' precedence; and the command line's argument parser
// and its wording of violations (tools/cli).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "args.h"
#include "base64.h"
#include "data_paths.h"
#include "generation_request.h"
#include "json_fields.h"
#include "progress_bar.h"

#include <cmath>
#include <cstdio>
#include "request_flags.h"
#include "scene_request.h"
#include "support/meshes.h"

namespace hoidini::test {
namespace {

using api::FieldViolation;
using nlohmann::json;

// A mesh object made in memory: the 10 cm box as OBJ text, `scale` times its size.
std::string box_obj(double scale = 1) {
  const geometry::Mesh m = box_mesh({0.05f, 0.05f, 0.05f});
  std::string s;
  for (int64_t v = 0; v < m.num_vertices(); ++v)
    s += "v " + std::to_string(m.vertex(v)[0] * scale) + " " + std::to_string(m.vertex(v)[1] * scale) + " " +
         std::to_string(m.vertex(v)[2] * scale + 0.05 * scale) + "\n";
  for (size_t f = 0; f < m.faces.size(); f += 3)
    s += "f " + std::to_string(m.faces[f] + 1) + " " + std::to_string(m.faces[f + 1] + 1) + " " +
         std::to_string(m.faces[f + 2] + 1) + "\n";
  return s;
}

api::GenerationRequest valid_request() {
  api::GenerationRequest r;
  r.prompt = "lift the mug";
  r.object.library = "mug";
  return r;
}

// The fields of the violations, in order.
std::vector<std::string> fields(const std::vector<FieldViolation>& v) {
  std::vector<std::string> out;
  for (const FieldViolation& x : v) out.push_back(x.field);
  return out;
}

// One change to a valid request gives exactly the violation of `field`, whose description says `part`.
void expect_violation(const std::function<void(api::GenerationRequest&)>& change, const std::string& field,
                      const std::string& part) {
  api::GenerationRequest r = valid_request();
  change(r);
  const std::vector<FieldViolation> v = r.validate();
  ASSERT_EQ(v.size(), 1u) << field << ": " << testing::PrintToString(fields(v));
  EXPECT_EQ(v[0].field, field);
  EXPECT_NE(v[0].description.find(part), std::string::npos) << v[0].description;
}

TEST(JobLayer, AValidRequestHasNoViolation) {
  EXPECT_TRUE(valid_request().validate().empty());
}

TEST(JobLayer, EveryFieldHasItsViolation) {
  using R = api::GenerationRequest;
  expect_violation([](R& r) { r.prompt.clear(); }, "prompt", "is required");
  expect_violation([](R& r) { r.prompt.assign(1001, 'a'); }, "prompt", "longer than 1000 bytes");
  expect_violation([](R& r) { r.prompt = "caf\xc3"; }, "prompt", "not valid UTF-8");
  expect_violation([](R& r) { r.object.library.clear(); }, "object", "exactly one");
  expect_violation([](R& r) { r.object.mesh = api::mesh_object_from_memory(box_obj(), "obj", "box.obj"); }, "object",
                   "exactly one");
  expect_violation([](R& r) { r.frames = 0; }, "frames", "must be in [1, 4000], got 0");
  expect_violation([](R& r) { r.frames = 4001; }, "frames", "got 4001");
  expect_violation([](R& r) { r.samples = 17; }, "samples", "must be in [1, 16], got 17");
  expect_violation([](R& r) { r.guidance = -1; }, "guidance", "must be in [0, 20]");
  expect_violation([](R& r) { r.guidance = NAN; }, "guidance", "must be in [0, 20]");
  expect_violation([](R& r) { r.table_height = 2; }, "tableHeight", "must be in [0.3, 1.5] m, got 2");
  expect_violation([](R& r) { r.scene.table = api::TableRequest{.size = std::array{0.05, 1.0}}; }, "scene.table.size",
                   "each side in [0.1, 5] m");
  expect_violation([](R& r) { r.scene.object = api::ObjectPlacement{}; }, "scene.object", "exactly one of");
  expect_violation(
      [](R& r) {
        r.scene.object = api::ObjectPlacement{.translation = std::array{0.0, 0.6, 0.8}, .yaw_deg = 10.0};
      },
      "scene.object.yawDeg", "goes with 'onTable'");
  expect_violation(
      [](R& r) {
        r.scene.object = api::ObjectPlacement{.quaternion = std::array{0.0, 0.0, 0.0, 1.0},
                                              .on_table = std::array{0.0, 0.6}};
      },
      "scene.object.quaternion", "goes with 'translation'");
  expect_violation(
      [](R& r) {
        r.scene.object = api::ObjectPlacement{.translation = std::array{0.0, 0.6, 0.8},
                                              .quaternion = std::array{0.0, 0.0, 0.0, 0.0}};
      },
      "scene.object.quaternion", "finite non-zero");
  expect_violation([](R& r) { r.scene.start = api::StartPoseRequest{.yaw_deg = NAN}; }, "scene.start.yawDeg",
                   "must be finite");
  expect_violation([](R& r) { r.scene.table = api::TableRequest{.size = std::array<double, 2>{NAN, 1.0}}; }, "scene.table.size",
                   "each side in [0.1, 5] m");
  expect_violation(
      [](R& r) {
        r.start.sequence = std::make_shared<data::Sequence>();
        r.scene.start = api::StartPoseRequest{};
      },
      "scene", "must be empty when the start is a sequence's");
  expect_violation(
      [](R& r) {
        r.start.sequence = std::make_shared<data::Sequence>();
        r.table_height = 0.8;
      },
      "tableHeight", "must be unset when the start is a sequence's");
  expect_violation([](R& r) { r.start.first_frame = -1; }, "start.firstFrame", "must be >= 0");
  expect_violation([](R& r) { r.goals = {{115, {0, 0.5, 0.8}, std::nullopt}}; }, "goals[0].frame",
                   "outside the output's frames [0, 115), got 115");
  expect_violation([](R& r) { r.goals = {{50, {0, 0.5, 0.8}}, {60, {0, NAN, 0.8}}}; }, "goals[1].translation",
                   "must be finite");
  expect_violation([](R& r) { r.goals = {{50, {0, 0.5, 0.8}, std::array{0.0, 0.0, 0.0, 0.0}}}; },
                   "goals[0].quaternion", "non-zero");
  expect_violation([](R& r) { r.dno.steps = std::array<int64_t, 2>{10, 0}; }, "dno.steps[1]",
                   "must be in [1, 5000], got 0");
  expect_violation([](R& r) { r.dno.lr = std::array{0.0, 0.3}; }, "dno.lr[0]", "must be in (0, 10], got 0");
  expect_violation([](R& r) { r.dno.cg_scale = 101; }, "dno.cgScale", "must be in [0, 100], got 101");
  expect_violation([](R& r) { r.dno.contact_refit = -1; }, "dno.contactRefit", "must be in [0, 5000], got -1");
  expect_violation([](R& r) { r.dno.grasp_refine = 5001; }, "dno.graspRefine", "must be in [0, 5000], got 5001");
  expect_violation([](R& r) { r.threads = -2; }, "threads", "must be in [0, 256], got -2");
  // The limits are the caller's.
  api::GenerationRequest r = valid_request();
  r.frames = 5000;
  api::RequestLimits limits;
  limits.max_frames = 6000;
  EXPECT_TRUE(r.validate(limits).empty());
}

TEST(JobLayer, ViolationsAddUpAcrossFields) {
  api::GenerationRequest r;
  r.frames = 0;
  r.samples = 0;
  EXPECT_EQ(fields(r.validate()), (std::vector<std::string>{"prompt", "object", "frames", "samples"}));
}

TEST(JobLayer, JsonRoundTripKeepsEveryValue) {
  api::GenerationRequest r = valid_request();
  r.scene.table = api::TableRequest{.center = std::array{0.1, 0.7}, .height = 0.8};
  r.scene.object = api::ObjectPlacement{.on_table = std::array{0.0, 0.6}, .yaw_deg = 20.0};
  r.goals = {{100, {0.1, 0.5, 0.9}, std::array{0.0, 0.0, 0.0, 1.0}}, {110, {0.2, 0.5, 0.9}, std::nullopt}};
  r.frames = 215;
  r.samples = 3;
  r.seed = 18446744073709551615ull;
  r.mode = dno::Mode::NnContacts;
  r.guidance = 2.5;
  r.dno.steps = std::array<int64_t, 2>{10, 20};
  r.dno.lr = std::array{0.1, 0.2};
  r.dno.cg_scale = 3;
  r.dno.contact_refit = 7;
  r.dno.grasp_refine = 9;
  r.keep_phases = true;
  const json j = r.to_json();
  EXPECT_EQ(j["seed"], "18446744073709551615") << "proto3 JSON writes 64-bit integers as strings";
  EXPECT_EQ(j["dno"]["contactRefit"], 7);
  EXPECT_EQ(j["scene"]["object"]["onTable"], json({0.0, 0.6}));
  std::vector<FieldViolation> v;
  const api::GenerationRequest back = api::request_from_json(j, v);
  EXPECT_TRUE(v.empty()) << testing::PrintToString(fields(v));
  EXPECT_EQ(back.to_json(), j);
  // Unset values are null in the JSON and unset again when read back.
  const json d = valid_request().to_json();
  EXPECT_TRUE(d["seed"].is_null() && d["tableHeight"].is_null() && d["dno"]["steps"].is_null());
  const api::GenerationRequest dd = api::request_from_json(d, v);
  EXPECT_TRUE(v.empty());
  EXPECT_FALSE(dd.seed.has_value());
  EXPECT_FALSE(dd.dno.steps.has_value());
}

// The violations of a JSON body, by field.
std::vector<std::string> json_fields(const json& body, const api::MeshResolver& resolve = {}) {
  std::vector<FieldViolation> v;
  api::request_from_json(body, v, resolve);
  return fields(v);
}

TEST(JobLayer, JsonViolationsNameTheField) {
  const json ok = {{"prompt", "lift the mug"}, {"object", {{"library", "mug"}}}};
  EXPECT_TRUE(json_fields(ok).empty());
  const auto with = [&](const std::string& key, const json& value) {
    json b = ok;
    b[key] = value;
    return json_fields(b);
  };
  using V = std::vector<std::string>;
  EXPECT_EQ(json_fields(json::array()), V{""}) << "the body must be an object";
  EXPECT_EQ(json_fields({{"object", {{"library", "mug"}}}}), V{"prompt"});
  EXPECT_EQ(json_fields({{"prompt", "x"}}), V{"object"});
  EXPECT_EQ(with("frames", "ten"), V{"frames"});
  EXPECT_EQ(with("frames", 11.5), V{"frames"});
  EXPECT_EQ(with("frames", 0), V{"frames"});
  EXPECT_EQ(with("seed", -1), V{"seed"});
  EXPECT_EQ(with("seed", "12x"), V{"seed"});
  EXPECT_EQ(with("seed", "18446744073709551616"), V{"seed"}) << "2^64";
  EXPECT_TRUE(with("seed", 42).empty());
  EXPECT_EQ(with("mode", "fastest"), V{"mode"});
  EXPECT_EQ(with("guidance", "3"), V{"guidance"});
  EXPECT_EQ(with("keepPhases", 1), V{"keepPhases"});
  EXPECT_EQ(with("threads", 2), V{"threads"}) << "not part of the service's body";
  EXPECT_EQ(with("frame", 100), V{"frame"}) << "unknown field";
  EXPECT_EQ(with("goals", {{{"frame", 50}}}), V{"goals[0].translation"});
  EXPECT_EQ(with("goals", {{{"frame", 50}, {"translation", {0, 1}}}}), V{"goals[0].translation"});
  EXPECT_EQ(with("goals", {{{"frame", 500}, {"translation", {0, 0.5, 1}}}}), V{"goals[0].frame"});
  {
    // A shape error in goals[1] hides nothing of goals[10]'s, an unknown key nothing of a known one's.
    json goals = json::array();
    for (int i = 0; i < 11; ++i) goals.push_back({{"frame", 50}, {"translation", {0, 0.5, 1}}});
    goals[1]["translation"] = "x";
    goals[10]["frame"] = 500;
    json b = ok;
    b["goals"] = goals;
    b["s"] = 1;
    b["samples"] = 0;
    EXPECT_EQ(json_fields(b), (V{"s", "goals[1].translation", "samples", "goals[10].frame"}));
  }
  EXPECT_EQ(with("dno", {{"steps", {1, 2, 3}}}), V{"dno.steps"});
  EXPECT_EQ(with("dno", {{"steps", {1, "x"}}}), V{"dno.steps[1]"});
  EXPECT_EQ(with("dno", {{"lr", {0.1, -1}}}), V{"dno.lr[1]"});
  EXPECT_EQ(with("scene", {{"table", {{"size", {0.5}}}}}), V{"scene.table.size"});
  EXPECT_EQ(with("scene", {{"table", {{"yaw_deg", 3}}}}), V{"scene.table.yaw_deg"}) << "camelCase only";
  EXPECT_EQ(with("object", {{"library", "mug"}, {"meshId", "x"}}), V{"object"});
  EXPECT_EQ(with("object", {{"library", "mug"}, {"colour", "red"}}), V{"object.colour"}) << "one object, one unknown key";
  EXPECT_EQ(with("object", {{"meshId", "abc"}}), V{"object.meshId"}) << "no resolver, no mesh";
  EXPECT_EQ(with("object", {{"mesh", {{"format", "obj"}, {"data", "not base64!"}}}}), V{"object.mesh.data"});
  EXPECT_EQ(with("object", {{"mesh", {{"format", "xyz"}, {"data", ""}}}}), V{"object.mesh.format"});
  EXPECT_EQ(with("object", {{"mesh", {{"format", "obj"}, {"data", api::base64_encode("v 0 0 0\n")}}}}),
            V{"object.mesh.data"})
      << "not a usable mesh";
  EXPECT_EQ(with("object", {{"mesh", {{"format", "obj"}, {"data", ""}, {"units", "feet"}}}}), V{"object.mesh.units"});
  // null is unset, as proto3 JSON reads it.
  EXPECT_TRUE(with("tableHeight", nullptr).empty());
}

TEST(JobLayer, JsonMeshObjectsInlineOrById) {
  // Inline: a 10 cm box given in millimetres is read as millimetres, and says so.
  const json inline_mesh = {{"prompt", "lift it"},
                            {"object", {{"mesh", {{"format", "obj"}, {"data", api::base64_encode(box_obj(1000))}}}}}};
  std::vector<FieldViolation> v;
  const api::GenerationRequest r = api::request_from_json(inline_mesh, v);
  ASSERT_TRUE(v.empty()) << testing::PrintToString(fields(v));
  ASSERT_TRUE(r.object.mesh);
  EXPECT_EQ(r.object.mesh->loaded.units, geometry::Units::Millimetres);
  EXPECT_DOUBLE_EQ(r.object.mesh->loaded.scale, 0.001);
  EXPECT_EQ(r.to_json()["object"]["mesh"]["units"], "millimetres");
  EXPECT_FALSE(r.to_json()["object"]["mesh"].contains("data")) << "the echo has no mesh bytes";
  // Explicit units win over the guess.
  json explicit_units = inline_mesh;
  explicit_units["object"]["mesh"]["units"] = "metres";
  v.clear();
  EXPECT_EQ(api::request_from_json(explicit_units, v).object.mesh, nullptr) << "100 m: implausible";
  EXPECT_EQ(fields(v), std::vector<std::string>{"object.mesh.data"});
  // By id, through the caller's store.
  const auto stored = api::mesh_object_from_memory(box_obj(), "obj", "box-1");
  const api::MeshResolver resolve = [&](const std::string& id) {
    return id == "box-1" ? stored : nullptr;
  };
  v.clear();
  const api::GenerationRequest by_id =
      api::request_from_json({{"prompt", "lift it"}, {"object", {{"meshId", "box-1"}}}}, v, resolve);
  EXPECT_TRUE(v.empty());
  EXPECT_EQ(by_id.object.mesh, stored);
  EXPECT_EQ(json_fields({{"prompt", "x"}, {"object", {{"meshId", "box-2"}}}}, resolve),
            std::vector<std::string>{"object.meshId"});
}

TEST(JobLayer, SceneReadsBothKeyStyles) {
  const json snake = {{"table", {{"center", {0.1, 0.8}}, {"yaw_deg", 5}}},
                      {"object", {{"on_table", {-0.1, 0.7}}, {"yaw_deg", 30}}},
                      {"start", {{"position", {0.2, 0.1}}, {"yaw_deg", 10}}}};
  std::vector<FieldViolation> v;
  api::FieldReader snake_reader(v, api::KeyStyle::Snake);
  const api::SceneRequest s = api::parse_scene(snake, snake_reader, "scene");
  EXPECT_TRUE(v.empty()) << testing::PrintToString(fields(v));
  EXPECT_EQ(api::scene_request_json(s, api::KeyStyle::Snake), snake);
  const json camel = api::scene_request_json(s, api::KeyStyle::Camel);
  EXPECT_EQ(camel["object"]["onTable"], json({-0.1, 0.7}));
  api::FieldReader camel_reader(v, api::KeyStyle::Camel);
  EXPECT_EQ(api::scene_request_json(api::parse_scene(camel, camel_reader, "scene"), api::KeyStyle::Snake), snake);
  EXPECT_TRUE(v.empty());
  // The file's violations name its own keys.
  api::parse_scene({{"table", {{"heigth", 1}}}, {"start", {{"yaw_deg", "x"}}}}, snake_reader, "scene");
  EXPECT_EQ(fields(v), (std::vector<std::string>{"scene.table.heigth", "scene.start.yaw_deg"}));
}

TEST(JobLayer, SceneResolutionRefusesImpossiblePlacements) {
  const geometry::Mesh box = box_mesh({0.05f, 0.05f, 0.05f});
  std::vector<FieldViolation> v;
  api::SceneRequest under;
  under.start = api::StartPoseRequest{.position = std::array{0.0, 0.65}};
  EXPECT_FALSE(api::resolve_scene(under, box, std::nullopt, "scene", api::KeyStyle::Camel, v));
  EXPECT_EQ(fields(v), std::vector<std::string>{"scene.start.position"});
  v.clear();
  api::SceneRequest off;
  off.object = api::ObjectPlacement{.on_table = std::array{3.0, 0.65}};
  EXPECT_FALSE(api::resolve_scene(off, box, std::nullopt, "scene", api::KeyStyle::Camel, v));
  EXPECT_EQ(fields(v), std::vector<std::string>{"scene.object.onTable"});
  v.clear();
  EXPECT_FALSE(api::resolve_scene({}, box, 0.2, "scene", api::KeyStyle::Camel, v));
  EXPECT_EQ(fields(v), std::vector<std::string>{"tableHeight"});
  v.clear();
  const auto s = api::resolve_scene({}, box, 0.9, "scene", api::KeyStyle::Camel, v);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->object->translation[2], 0.9 + 0.05, 1e-6) << "resting on the raised top";
}

TEST(JobLayer, Base64AndUtf8) {
  for (const std::string& s : std::vector<std::string>{"", "a", "ab", "abc", "abcd", std::string("\0\xff\x10", 3)})
    EXPECT_EQ(api::base64_decode(api::base64_encode(s)), s);
  EXPECT_EQ(api::base64_encode("hoidini"), "aG9pZGluaQ==");
  for (const char* bad : {"aG9", "aG9pZGluaQ", "aG9p ZGlu", "a===", "=aaa", "ab=c"})
    EXPECT_FALSE(api::base64_decode(bad).has_value()) << bad;
  EXPECT_TRUE(api::valid_utf8("plain ascii"));
  EXPECT_TRUE(api::valid_utf8("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80"));
  for (const char* bad : {"\xc3", "\xc0\xaf", "\xed\xa0\x80", "\xf4\x90\x80\x80", "\xff", "a\x80"})
    EXPECT_FALSE(api::valid_utf8(bad)) << testing::PrintToString(std::string(bad));
}

TEST(JobLayer, DataPathsFollowFlagsThenEnvironmentThenTheExecutable) {
  unsetenv("HOIDINI_DATA_DIR");
  unsetenv("HOIDINI_MODEL");
  unsetenv("HOIDINI_OBJECTS");
  unsetenv("HOIDINI_BUILTIN_BODY");
  namespace fs = std::filesystem;
  const fs::path exe = fs::path(api::executable_path());
  const api::DataPaths d = api::resolve_data_paths();
  EXPECT_EQ(d.data_dir, (exe.parent_path().parent_path() / "share" / "hoidini").string());
  EXPECT_EQ(d.model, d.data_dir + "/models/embedded.safetensors");
  EXPECT_EQ(d.body, d.data_dir + "/body/builtin_body.safetensors");
  EXPECT_EQ(d.objects, d.data_dir + "/objects");
  EXPECT_EQ(d.scripts, d.data_dir + "/scripts");
  setenv("HOIDINI_DATA_DIR", "/env/data", 1);
  setenv("HOIDINI_MODEL", "/env/m.safetensors", 1);
  const api::DataPaths e = api::resolve_data_paths();
  EXPECT_EQ(e.model, "/env/m.safetensors");
  EXPECT_EQ(e.objects, "/env/data/objects");
  const api::DataPaths f = api::resolve_data_paths({"/flag/data", "/flag/m.safetensors", "", "/flag/objects"});
  EXPECT_EQ(f.model, "/flag/m.safetensors");
  EXPECT_EQ(f.body, "/flag/data/body/builtin_body.safetensors");
  EXPECT_EQ(f.objects, "/flag/objects");
  setenv("HOIDINI_BUILTIN_BODY", "/env/body.safetensors", 1);
  EXPECT_EQ(api::resolve_data_paths({"/flag/data"}).body, "/env/body.safetensors");
  unsetenv("HOIDINI_DATA_DIR");
  unsetenv("HOIDINI_MODEL");
  unsetenv("HOIDINI_BUILTIN_BODY");
}

TEST(CommandLine, ArgsParseTypedValuesAndRefuseBadOnes) {
  std::string text;
  int64_t n = 5;
  std::optional<double> x;
  std::optional<std::array<int64_t, 2>> pair;
  std::vector<std::string> list;
  bool flag = false;
  std::vector<std::string> repeated;
  const auto make = [&] {
    cli::Args a("usage: test");
    a.option("--text", text, "T", "text")
        .option("--n", n, "N", "a count")
        .option("--x", x, "X", "a number")
        .option("--pair", pair, "A,B", "two counts")
        .option("--list", list, "A,B", "names")
        .flag("--flag", flag, "a switch")
        .custom(
            "--item",
            [&](const std::string& v) {
              if (v == "bad") return std::string("must not be bad");
              repeated.push_back(v);
              return std::string();
            },
            "V", "repeatable");
    return a;
  };
  cli::Args a = make();
  ASSERT_TRUE(a.parse({"--text", "hello world", "--n", "-3", "--x", "2.5", "--pair", "4,5", "--list", "a,,b", "--flag",
                       "--item", "i", "--item", "j"}));
  EXPECT_EQ(text, "hello world");
  EXPECT_EQ(n, -3);
  EXPECT_EQ(x, 2.5);
  EXPECT_EQ(pair, (std::array<int64_t, 2>{4, 5}));
  EXPECT_EQ(list, (std::vector<std::string>{"a", "b"}));
  EXPECT_TRUE(flag);
  EXPECT_EQ(repeated, (std::vector<std::string>{"i", "j"}));
  EXPECT_FALSE(make().parse({"--n", "1", "--help"}));
  const auto error = [&](const std::vector<std::string>& args) {
    try {
      make().parse(args);
    } catch (const cli::UsageError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error({"--n", "ten"}), "--n must be an integer, got 'ten'");
  EXPECT_EQ(error({"--n", "1.5"}), "--n must be an integer, got '1.5'");
  EXPECT_EQ(error({"--x", "inf"}), "--x must be a number, got 'inf'");
  EXPECT_EQ(error({"--pair", "4"}), "--pair must be two integers A,B, got '4'");
  EXPECT_EQ(error({"--pair", "4,,5"}), "--pair must be two integers A,B, got '4,,5'");
  EXPECT_EQ(error({"--n"}), "--n needs a value");
  EXPECT_EQ(error({"--bogus", "1"}), "unknown option '--bogus' (see --help)");
  EXPECT_EQ(error({"--item", "bad"}), "--item must not be bad");
  const std::string usage = make().usage();
  EXPECT_NE(usage.find("  --pair A,B             two counts\n"), std::string::npos) << usage;
}

TEST(CommandLine, ViolationsInTheCommandLinesWords) {
  const cli::FlagNames names{{"40:0,0.5,0.8", "500:0,0.5,0.8"}, "my_scene.json"};
  const auto say = [&](const std::string& field, const std::string& d) { return cli::flag_message({field, d}, names); };
  EXPECT_EQ(say("frames", "must be in [1, 4000], got 0"), "--frames must be in [1, 4000], got 0");
  EXPECT_EQ(say("tableHeight", "must be ..."), "--table-height must be ...");
  EXPECT_EQ(say("dno.steps[1]", "must be ..."), "--dno-steps P2 must be ...");
  EXPECT_EQ(say("dno.graspRefine", "must be ..."), "--grasp-refine must be ...");
  EXPECT_EQ(say("object.library", "is not a library object"), "--object is not a library object");
  EXPECT_EQ(say("goals[1].frame", "is outside"), "--goal '500:0,0.5,0.8': frame is outside");
  EXPECT_EQ(say("scene.object.onTable", "is off the table"), "my_scene.json: object.on_table is off the table");
  EXPECT_EQ(say("scene", "must be empty"), "my_scene.json: must be empty");
  EXPECT_EQ(say("start.firstFrame", "must be >= 0"), "start.firstFrame must be >= 0") << "no flag: the field";
  api::GoalRequest g;
  EXPECT_EQ(cli::parse_goal("40:0.1,0.2,0.9:0,0,0,2", g), "");
  EXPECT_EQ(g.frame, 40);
  EXPECT_EQ(g.translation, (std::array{0.1, 0.2, 0.9}));
  EXPECT_EQ(g.quaternion, (std::array{0.0, 0.0, 0.0, 2.0}));
  EXPECT_NE(cli::parse_goal("x:0,0,0", g), "");
  EXPECT_NE(cli::parse_goal("40:0,0", g), "");
  EXPECT_NE(cli::parse_goal("40:0,0,0:1,2,3", g), "");
  EXPECT_NE(cli::parse_goal("40", g), "");
}

// What the job's bar prints: the share of the work, not of the steps, and no ETA before a rate since
// the first step exists.
TEST(CommandLine, TheJobBarShowsTheShareOfTheWork) {
  const auto line = [](int64_t done, const std::string& note, std::optional<cli::ProgressBar::Work> work) {
    std::FILE* f = std::tmpfile();
    {
      cli::ProgressBar bar("generate", 100, "step", f);
      bar.update(done, 0.5, note, work);
    }
    std::rewind(f);
    std::string out(4096, '\0');
    out.resize(std::fread(out.data(), 1, out.size(), f));
    std::fclose(f);
    return out;
  };
  const std::string first = line(10, "phase0", cli::ProgressBar::Work{0.01, std::nan("")});
  EXPECT_NE(first.find("10/100   1% 0.50 s/step ETA - phase0"), std::string::npos) << first;
  const std::string late = line(60, "phase3", cli::ProgressBar::Work{0.9, 12});
  EXPECT_NE(late.find("60/100  90% 0.50 s/step ETA 0:12 phase3"), std::string::npos) << late;
  const std::string steps = line(60, "rate", std::nullopt);  // no work: the steps and the rate
  EXPECT_NE(steps.find("60/100  60% 0.50 s/step ETA 0:20 rate"), std::string::npos) << steps;
}

}  // namespace
}  // namespace hoidini::test
