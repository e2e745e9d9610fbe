// `cmake --install` gives a tree that runs on its own: bin/hoidini, bin/hoidini-server and
// share/hoidini (model, body, objects, scripts); the binaries hold no source or build path; the tree,
// moved elsewhere, runs `hoidini generate` and starts `hoidini-server` from another working
// directory with the source and build trees out of reach (hidden under empty mounts in a private
// mount namespace when `unshare` may make one).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/assets.h"
#include "support/commands.h"
#include "support/generate_fixture.h"

namespace hoidini::test {
namespace {

namespace fs = std::filesystem;

std::string quoted(const std::string& s) { return "'" + s + "'"; }

// A fresh folder outside the source and build trees.
std::string temp_dir() {
  std::string t = (fs::temp_directory_path() / "hoidini-install-XXXXXX").string();
  if (!mkdtemp(t.data())) throw std::runtime_error("mkdtemp failed");
  return t;
}

// Removes the folder when the test ends, passed or not.
struct RemoveAtExit {
  std::string dir;
  ~RemoveAtExit() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

TEST(Install, TheInstalledTreeRunsOnItsOwnFromAnotherPlace) {
  const std::string tmp = temp_dir();
  const RemoveAtExit cleanup{tmp};
  const std::string src = fs::canonical(source_dir()).string(),
                    build = fs::canonical(HOIDINI_BUILD_DIR).string();
  const CommandResult inst =
      run_command(std::string(HOIDINI_CMAKE) + " --install " + quoted(build) + " --prefix " + quoted(tmp + "/a"));
  ASSERT_EQ(inst.code, 0) << inst.out;
  // Moved after installing: nothing may depend on the prefix it was installed to.
  const std::string root = tmp + "/moved";
  fs::rename(tmp + "/a", root);
  for (const char* f : {"bin/hoidini", "bin/hoidini-server", "share/hoidini/models/embedded.safetensors",
                        "share/hoidini/body/builtin_body.safetensors", "share/hoidini/objects/index.json",
                        "share/hoidini/objects/mug.ply", "share/hoidini/scripts/plot_training.py"})
    EXPECT_TRUE(fs::is_regular_file(root + "/" + f)) << f;
  EXPECT_FALSE(fs::is_symlink(root + "/share/hoidini/objects")) << "copied, not linked to the sources";
  // No path of the source or build tree is compiled in.
  for (const char* b : {"bin/hoidini", "bin/hoidini-server"}) {
    const std::string binary = read_all(root + "/" + b);
    ASSERT_GT(binary.size(), 1000u) << b;
    EXPECT_EQ(binary.find(src), std::string::npos) << b << " names the source tree " << src;
    EXPECT_EQ(binary.find(build), std::string::npos) << b << " names the build tree " << build;
  }

  const std::string work = tmp + "/work";
  fs::create_directories(work);
  // The job as a script: hide the trees (when it can), then generate from the work folder.
  const bool can_hide = run_command("unshare --mount --propagation private true").code == 0;
  if (!can_hide) std::fprintf(stderr, "test_install: no mount namespace here; the trees stay visible\n");
  const std::string script = tmp + "/run.sh";
  std::ofstream(script) << "set -e\n"
                        << (can_hide ? "mount -t tmpfs none " + quoted(build) + "\nmount -t tmpfs none " + quoted(src) +
                                           "\ntest ! -e " + quoted(src + "/models") + "\n"
                                     : "")
                        << "cd " << quoted(work) << "\n"
                        << "env -u HOIDINI_MODEL -u HOIDINI_DATA_DIR -u HOIDINI_OBJECTS -u HOIDINI_BUILTIN_BODY "
                        << quoted(root + "/bin/hoidini")
                        << " generate --prompt 'lift the mug' --object mug --frames 40 --mode inference_only"
                           " --out out\n"
                        // The service finds its model the same way: ready, and /v1/info names it.
                        << quoted(root + "/bin/hoidini-server") << " --port 0 --data-dir sd > server.out &\n"
                        << "pid=$!\nfor i in $(seq 300); do\n"
                        << "  port=$(sed -n 's/^listening on http:.*:\\([0-9]*\\)$/\\1/p' server.out)\n"
                        << "  [ -n \"$port\" ] && curl -fs http://127.0.0.1:$port/readyz >/dev/null && break\n"
                        << "  sleep 0.1\ndone\n"
                        << "curl -fs http://127.0.0.1:$port/v1/info > info.json\n"
                        << "kill -TERM $pid\nwait $pid\n";
  const std::string run = (can_hide ? "unshare --mount --propagation private sh " : "sh ") + quoted(script);
  const CommandResult r = run_command(run);
  ASSERT_EQ(r.code, 0) << run << "\n" << r.out;
  const nlohmann::json j = nlohmann::json::parse(read_all(work + "/out/sample_0.json"));
  EXPECT_EQ(j["frames"], 40);
  EXPECT_EQ(j["provenance"]["model"]["fnv1a64"], fnv1a64_of_file(embedded_model_file()));
  EXPECT_EQ(j["provenance"]["model"]["file"], "embedded.safetensors");
  const nlohmann::json info = nlohmann::json::parse(read_all(work + "/info.json"));
  EXPECT_EQ(info["ready"], true);
  EXPECT_EQ(info["model"], "embedded.safetensors@" + j["provenance"]["model"]["fnv1a64"].get<std::string>());
}

}  // namespace
}  // namespace hoidini::test
