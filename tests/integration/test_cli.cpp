// The real `hoidini` binary: `info` on a model file, and clear errors with exit codes on bad input.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "nn/model_file.h"
#include "support/commands.h"
#include "support/cphoi_fixture.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

CommandResult run_cli(const std::string& args) {
  return run_command(std::string(HOIDINI_CLI) + " " + args);
}

TEST(Cli, InfoDescribesAModel) {
  CphoiFixture<float> fx(1, 1);
  const std::string path = work_dir("cli") + "/tiny.safetensors";
  nn::write_model(path, fx.cfg, fx.params, {{"trained_steps", "7"}});
  const CommandResult r = run_cli("info --model " + path);
  ASSERT_EQ(r.code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["format"], "hoidini-cphoi");
  EXPECT_EQ(j["config"]["latent_dim"], 16);
  EXPECT_EQ(j["parameters"]["trainable"].get<int64_t>(), fx.params.layout().trainable_size());
  EXPECT_EQ(j["provenance"]["trained_steps"], "7");
  EXPECT_EQ(j["vocabulary_size"].get<size_t>(), fx.cfg.compact_text.vocab.size());
}

TEST(Cli, BadInputGivesOneLineAndNonZeroExit) {
  CommandResult r = run_cli("info --model /nonexistent/model.safetensors");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("/nonexistent/model.safetensors: cannot read"), std::string::npos) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  r = run_cli("info");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("--model FILE is required"), std::string::npos);
  r = run_cli("frobnicate");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("unknown command 'frobnicate'"), std::string::npos);
  r = run_cli("");
  EXPECT_EQ(r.code, 2);
  r = run_cli("--help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("usage: hoidini"), std::string::npos);
}

}  // namespace
}  // namespace hoidini::test
