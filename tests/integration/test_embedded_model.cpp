// The shipped models as models/README.md describes them. models/embedded.safetensors is the model
// `hoidini generate` uses when none is named, and on synthetic data it was not trained on (a seed
// the training set did not use) its x0 loss is at most half the repeat-last baseline, the bar the
// issue sets, while an untrained model scored the same way is not. The action classifier,
// models/action_classifier.safetensors, recognises the action of nine in ten sequences of another
// unused seed, while one trained for a single step does not, and every result of generate says
// what it read.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "support/commands.h"
#include "support/errors.h"
#include "support/generate_fixture.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

const std::string kModel = HOIDINI_SOURCE_DIR "/models/embedded.safetensors";
const std::string kClassifier = HOIDINI_SOURCE_DIR "/models/action_classifier.safetensors";

std::string cli() {
  return std::string(HOIDINI_CLI);
}

// A dataset synthesised into the test folder once per process, with `flags` (a seed the training
// set did not use).
std::string synthesized(const std::string& name, const std::string& flags) {
  static std::map<std::string, std::string> done;
  if (const auto it = done.find(name); it != done.end()) return it->second;
  const std::string d = work_dir("embedded_model") + "/" + name;
  fs::remove_all(d);
  const CommandResult r = run_command(cli() + " synthesize --out " + d + " " + flags + " > /dev/null 2>&1");
  if (r.code != 0) throw std::runtime_error("synthesize " + flags + " failed: " + r.out);
  return done[name] = d;
}

// Four objects x every action that fits them, two sequences each, half of them in the val split.
std::string fresh_data() {
  return synthesized("fresh", "--objects mug,bottle,box,bowl --per-pair 2 --seed 1218 --val 0.5 --test 0");
}

json score(const std::string& model) {
  const CommandResult r = run_command(cli() + " train --score " + model + " --data " + fresh_data() + " 2>&1");
  EXPECT_EQ(r.code, 0) << r.out;
  return json::parse(r.out);
}

TEST(EmbeddedModel, BeatsTheRepeatLastBaselineOnDataItWasNotTrainedOn) {
  const json s = score(kModel);
  EXPECT_EQ(s["windows"], 64) << s.dump();
  EXPECT_GT(s["baseline_repeat_last"].get<double>(), 0) << s.dump();
  EXPECT_LE(s["ratio"].get<double>(), 0.5) << s.dump();

  // An untrained model of the same shape, scored on the same windows, does not.
  const std::string untrained = work_dir("embedded_model") + "/untrained.safetensors";
  write_tiny_model(untrained, 3);
  EXPECT_GT(score(untrained)["ratio"].get<double>(), 0.5);

  // A model file that is not there: one line, exit 1.
  const CommandResult r =
      run_command(cli() + " train --score /nonexistent/m.safetensors --data " + fresh_data() + " 2>&1");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_TRUE(contains(r.out, "/nonexistent/m.safetensors")) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
}

TEST(EmbeddedModel, IsTheDefaultModelOfGenerate) {
  const std::string out = work_dir("embedded_model") + "/generate";
  fs::remove_all(out);
  const CommandResult r = run_command("env -u HOIDINI_MODEL " + cli() +
                                      " generate --prompt 'drink from the mug with the left hand' --object mug"
                                      " --frames 40 --seed 2 --mode inference_only --out " + out + " 2>&1");
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(out + "/sample_0.json");
  const json j = json::parse(in);
  EXPECT_EQ(j["provenance"]["model"]["fnv1a64"], fnv1a64_of_file(kModel));
  EXPECT_EQ(j["frames"], 40);
  // The shipped classifier read it: one of its eight actions, probabilities summing to 1, the
  // embedding of the realism metrics.
  const json& rec = j["metrics"]["recognition"];
  ASSERT_TRUE(rec.is_object()) << j["metrics"].dump();
  double sum = 0;
  for (const auto& [name, p] : rec["probabilities"].items()) sum += p.get<double>();
  EXPECT_NEAR(sum, 1, 1e-5);
  EXPECT_EQ(rec["probabilities"].size(), 8u);
  EXPECT_TRUE(rec["probabilities"].contains(rec["action"].get<std::string>()));
  EXPECT_EQ(rec["embedding"].size(), 64u);
  EXPECT_EQ(rec["classifier"], fnv1a64_of_file(kClassifier));
}

// Two objects x every action that fits them, one sequence each.
std::string fresh_actions() {
  return synthesized("fresh_actions", "--objects mug,bowl --per-pair 1 --seed 1219 --val 0.5 --test 0");
}

json score_classifier(const std::string& file) {
  const CommandResult r = run_command(cli() + " train-classifier --score " + file + " --data " +
                                      fresh_actions() + " 2>/dev/null");
  EXPECT_EQ(r.code, 0) << r.out;
  return json::parse(r.out);
}

TEST(ShippedClassifier, RecognisesTheActionsOfDataItWasNotTrainedOn) {
  const json s = score_classifier(kClassifier);
  EXPECT_GE(s["sequences"].get<int64_t>(), 14) << s.dump();
  EXPECT_GE(s["accuracy"].get<double>(), 0.9) << s.dump();
  // One step of training on the same data does not (the score can fail).
  const std::string one = work_dir("embedded_model") + "/one_step.safetensors";
  const CommandResult r = run_command(cli() + " train-classifier --data " + fresh_actions() + " --out " +
                                      one + " --steps 1 > /dev/null 2>&1");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_LT(score_classifier(one)["accuracy"].get<double>(), 0.6);
}

TEST(ShippedClassifier, BadArgumentsAndFilesGetOneLine) {
  CommandResult r = run_command(cli() + " train-classifier --score " + kClassifier + " 2>&1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, "--data DIR is required")) << r.out;
  r = run_command(cli() + " train-classifier --data /nonexistent --out /tmp/x --steps 0 2>&1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, "'steps' must be > 0")) << r.out;
  r = run_command(cli() + " train-classifier --score " + kModel + " --data /nonexistent 2>&1");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_TRUE(contains(r.out, "not an action classifier")) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  // A classifier named by $HOIDINI_CLASSIFIER must be there (only the default may be missing).
  r = run_command("HOIDINI_CLASSIFIER=/nonexistent/c.safetensors " + cli() +
                  " generate --prompt 'lift the mug' --object mug --frames 40 --mode inference_only --out " +
                  work_dir("embedded_model") + "/no_classifier 2>&1");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_TRUE(contains(r.out, "/nonexistent/c.safetensors: no such action classifier file")) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
}

TEST(EmbeddedModel, ScoreRefusesBadArgumentsWithOneLine) {
  // Refused before any data is read.
  CommandResult r = run_command(cli() + " train --score " + kModel + " 2>&1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, "--score MODEL needs --data DIR")) << r.out;
  r = run_command(cli() + " train --score " + kModel + " --data /nonexistent --out /tmp/x 2>&1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(contains(r.out, "takes only --data, --seed and --batch")) << r.out;
}

}  // namespace
}  // namespace hoidini::test
