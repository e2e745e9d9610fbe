// `hoidini train` as a user runs it: one-line errors with a non-zero exit for bad arguments and bad
// data, a short tiny-preset run that writes its outputs (the model readable by `hoidini info`), and
// --resume continuing to a larger step count.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "body/builtin_body.h"
#include "support/commands.h"
#include "support/errors.h"
#include "support/generate_fixture.h"
#include "support/train_fixture.h"
#include "support/twin.h"
#include "support/assets.h"

namespace hoidini::test {
namespace {

namespace fs = std::filesystem;

CommandResult train(const std::string& args) {
  return run_command(std::string(HOIDINI_CLI) + " train " + args + " 2>&1");
}

int lines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

// Long enough for the embedded preset's 115-frame windows too (docs/training.md measures with it).
// Each test has its own copy: ctest runs this file's tests in parallel processes.
std::string dataset() {
  static const std::string dir = [] {
    const std::string d = fresh_dir("train_cli", "data");
    make_train_dataset(d, 4, 2, 130, 9);
    return d;
  }();
  return dir;
}

TEST(TrainCli, BadArgumentsGiveOneLineAndExitTwo) {
  const std::string data = dataset(), out = work_dir("train_cli") + "/bad";
  const std::pair<std::string, std::string> cases[] = {
      {"--out " + out, "--data DIR and --out DIR are required"},
      {"--data " + data + " --out " + out + " --preset huge", "unknown training preset 'huge'"},
      {"--data " + data + " --out " + out + " --steps 0", "--steps must be >= 1, got 0"},
      {"--data " + data + " --out " + out + " --steps ten", "--steps must be an integer, got 'ten'"},
      {"--data " + data + " --out " + out + " --batch", "--batch needs a value"},
      {"--data " + data + " --out " + out + " --frobnicate 3", "unknown option '--frobnicate'"},
      {"--data " + data + " --out " + out + " --resume --batch 4", "fixed by the checkpoint"},
      {"--data " + data + " --out " + out + " --init m.safetensors", "--init MODEL needs --steps N"},
      {"--data " + data + " --out " + out + " --init m.safetensors --steps 2 --preset tiny",
       "--preset does not apply"},
      {"--data " + data + " --out " + out + " --init m.safetensors --steps 2 --resume", "--resume alone"},
      {"--data " + data + " --out " + out + " --refit-unseen",
       "--refit-unseen applies to a fine-tune's start"},
  };
  for (const auto& [args, message] : cases) {
    const CommandResult r = train(args);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.out;
    EXPECT_TRUE(contains(r.out, message)) << args << "\n" << r.out;
    EXPECT_EQ(lines(r.out), 1) << args << "\n" << r.out;
  }
  EXPECT_FALSE(fs::exists(out));
}

TEST(TrainCli, BadDataGivesOneLineAndExitOne) {
  const std::string out = work_dir("train_cli") + "/bad_data";
  fs::remove_all(out);
  CommandResult r = train("--data /nonexistent/data --out " + out);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_TRUE(contains(r.out, "/nonexistent/data")) << r.out;
  EXPECT_EQ(lines(r.out), 1) << r.out;
  r = train("--data " + dataset() + " --out " + out + " --resume");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_TRUE(contains(r.out, "no checkpoint to resume")) << r.out;
  // A dataset whose object is neither a library object nor a mesh file.
  const std::string broken = work_dir("train_cli") + "/broken";
  fs::remove_all(broken);
  data::Dataset d = data::Dataset::create(broken);
  d.add(simple_sequence(builtin_body(), "s", "teapot", true, 40, 1), "train");
  d.write_index();
  r = train("--data " + broken + " --out " + out);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_TRUE(contains(r.out, "object 'teapot' is neither a library object nor a mesh file")) << r.out;
  EXPECT_EQ(lines(r.out), 1) << r.out;
}

TEST(TrainCli, ShortRunWritesItsOutputsAndResumes) {
  const std::string out = work_dir("train_cli") + "/run";
  fs::remove_all(out);
  CommandResult r = train("--data " + dataset() + " --out " + out + " --steps 4 --val-every 2 --no-plot");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(contains(r.out, "train [")) << r.out;  // the progress bar
  EXPECT_TRUE(contains(r.out, "ETA")) << r.out;
  for (const char* f : {"checkpoint.safetensors", "run.json", "log.csv", "model.safetensors"})
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  // A second fresh run into the same folder is refused.
  r = train("--data " + dataset() + " --out " + out + " --steps 4");
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(contains(r.out, "pass --resume")) << r.out;
  // Resumed to 6 steps: the log continues and the model says 6.
  r = train("--data " + dataset() + " --out " + out + " --resume --steps 6 --no-plot");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(contains(r.out, "resuming")) << r.out;
  std::ifstream log(out + "/log.csv");
  std::string line;
  int rows = 0;
  while (std::getline(log, line)) ++rows;
  EXPECT_EQ(rows, 7);
  r = run_command(std::string(HOIDINI_CLI) + " info --model " + out + "/model.safetensors");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["provenance"]["trained_steps"], "6");
  EXPECT_EQ(j["config"]["latent_dim"], 32);  // the tiny preset

  // That model continued for 3 steps in a fresh folder (a fine-tune): the lineage in its provenance.
  const std::string tuned = work_dir("train_cli") + "/tuned";
  fs::remove_all(tuned);
  r = train("--init " + out + "/model.safetensors --data " + dataset() + " --out " + tuned +
            " --steps 3 --lr 5e-4 --no-plot");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(contains(r.out, "(6 steps before)")) << r.out;
  r = run_command(std::string(HOIDINI_CLI) + " info --model " + tuned + "/model.safetensors");
  ASSERT_EQ(r.code, 0) << r.out;
  const auto t = nlohmann::json::parse(r.out);
  EXPECT_EQ(t["provenance"]["trained_steps"], "9");
  EXPECT_EQ(t["provenance"]["init_model"], "model.safetensors");
  EXPECT_EQ(t["provenance"]["init_trained_steps"], "6");
  const auto opts = nlohmann::json::parse(t["provenance"]["train_options"].get<std::string>());
  const auto first = nlohmann::json::parse(j["provenance"]["train_options"].get<std::string>());
  EXPECT_EQ(opts["lr"], 5e-4);                  // given
  EXPECT_EQ(opts["batch"], first["batch"]);     // the model's own
  EXPECT_EQ(opts["seed"], first["seed"].get<int>() + 1);  // fresh draws
  EXPECT_EQ(t["config"]["latent_dim"], 32);     // the model's configuration
}

}  // namespace
}  // namespace hoidini::test
