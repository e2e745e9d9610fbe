// The shipped model, models/embedded.safetensors, as models/README.md describes it: it is the model
// `hoidini generate` uses when none is named, and on synthetic data it was not trained on (a seed
// the training set did not use) its x0 loss is at most half the repeat-last baseline, the bar the
// issue sets, while an untrained model scored the same way is not.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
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

std::string cli() {
  return std::string(HOIDINI_CLI);
}

// Four objects x every action that fits them, two sequences each, half of them in the val split.
const std::string& fresh_data() {
  static const std::string dir = [] {
    const std::string d = work_dir("embedded_model") + "/fresh";
    fs::remove_all(d);
    const CommandResult r = run_command(cli() + " synthesize --out " + d +
                                        " --objects mug,bottle,box,bowl --per-pair 2 --seed 1218"
                                        " --val 0.5 --test 0 > /dev/null 2>&1");
    if (r.code != 0) throw std::runtime_error("synthesize failed: " + r.out);
    return d;
  }();
  return dir;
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
