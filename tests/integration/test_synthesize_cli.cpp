// The real `hoidini synthesize` binary: a small set is written as a dataset whose index lists every
// sequence with its labels, the summary reports the quality gates (and they pass), a preview GLB
// passes the Khronos validator, and bad requests fail with one line and leave nothing behind.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "data/sequence.h"
#include "support/commands.h"
#include "support/errors.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

CommandResult synthesize(const std::string& args) {
  return run_command(std::string(HOIDINI_CLI) + " synthesize " + args);
}

TEST(SynthesizeCli, WritesADatasetWithItsGates) {
  const std::string dir = work_dir("synthesize_cli") + "/set";
  fs::remove_all(dir);
  const CommandResult r = synthesize("--out " + dir + " --per-pair 2 --objects mug,box --actions lift,carry,place --glb");
  ASSERT_EQ(r.code, 0) << r.out;
  const json summary = json::parse(r.out.substr(r.out.find('{')));
  // lift: mug, box; carry: box; place: mug, box -> 5 pairs x 2.
  EXPECT_EQ(summary["sequences"], 10);
  EXPECT_TRUE(summary["gates"]["passed"].get<bool>());
  EXPECT_LT(summary["gates"]["penetration_mm"]["mean"].get<double>(), 2.0);
  const data::Dataset d = data::Dataset::open(dir);
  ASSERT_EQ(d.entries().size(), 10u);
  for (const auto& e : d.entries()) {
    const data::Sequence s = d.load(e);
    EXPECT_EQ(s.frames(), e.frames);
    EXPECT_GE(s.frames(), 115);
    EXPECT_NE(e.prompt.find(e.object == "box" ? "box" : "mug"), std::string::npos) << e.prompt;
    EXPECT_EQ(e.hand == "both", e.action == "carry") << e.id;
  }
  const CommandResult v = run_node("validate_glb.mjs", dir + "/" + d.entries().front().id + ".glb");
  EXPECT_EQ(v.code, 0) << v.out;
  EXPECT_FALSE(fs::exists(dir + ".partial"));
}

// A held-out object is made only on request; its prompts name its kind and all of its sequences are
// test (the training library never sees it).
TEST(SynthesizeCli, HeldOutObjectsAreTestOnlyAndNamedByTheirKind) {
  const std::string dir = work_dir("synthesize_cli") + "/held_out";
  fs::remove_all(dir);
  const CommandResult r = synthesize("--out " + dir + " --per-pair 2 --objects tall_mug,box --actions drink,lift --val 0 --test 0");
  ASSERT_TRUE(r.code == 0 || r.code == 3) << r.out;  // exit 3: a gate of so small a set may fail
  const data::Dataset d = data::Dataset::open(dir);
  ASSERT_EQ(d.entries().size(), 6u);  // drink: tall_mug; lift: tall_mug, box -> 3 pairs x 2
  int held_out = 0;
  for (const auto& e : d.entries()) {
    if (e.object != "tall_mug") {
      EXPECT_EQ(e.split, "train") << e.id << ": --val 0 --test 0 put every library object in train";
      continue;
    }
    ++held_out;
    EXPECT_EQ(e.split, "test") << e.id;
    EXPECT_NE(e.prompt.find("the mug"), std::string::npos) << e.prompt;
    EXPECT_EQ(e.prompt.find("tall"), std::string::npos) << e.prompt;
  }
  EXPECT_EQ(held_out, 4);
}

TEST(SynthesizeCli, BadRequestsFailWithOneLine) {
  const std::string dir = work_dir("synthesize_cli_bad");
  fs::create_directories(dir + "/full");
  std::ofstream(dir + "/full/x") << "x";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--out " + dir + "/full", "not an empty folder"},
      {"--out " + dir + "/a --per-pair 0", "--per-pair"},
      {"--out " + dir + "/b --per-pair x", "--per-pair must be an integer, got 'x'"},
      {"--out " + dir + "/c --actions juggle", "unknown action"},
      {"--out " + dir + "/d --objects teapot", "teapot"},
      {"--out " + dir + "/e --objects phone --actions pour", "no action fits"},
      {"--per-pair 1", "--out DIR is required"},
      {"--out " + dir + "/f --val 0.7 --test 0.5", "fractions"},
      {"--out " + dir + "/g --knees 2", "--knees must be in [0, 1.5]"},
  };
  for (const auto& [args, message] : cases) {
    const CommandResult r = synthesize(args);
    EXPECT_NE(r.code, 0) << args;
    EXPECT_TRUE(contains(r.out, message)) << args << " -> " << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << args << " -> " << r.out;
  }
  for (const char* sub : {"a", "b", "c", "d", "e", "f", "g"})
    EXPECT_FALSE(fs::exists(dir + "/" + sub)) << sub;
}

}  // namespace
}  // namespace hoidini::test
