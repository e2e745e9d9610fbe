#include "support/grab_fixture.h"

#include <filesystem>

#include "nn/check.h"
#include "support/twin.h"

namespace hoidini::test {

body::SmplxPaths GrabCase::smplx() const {
  const std::string m = dir + "/smplx";
  return {m + "/model.npz", m + "/hand_ids.json", m + "/segmentation.json", m + "/anchors.json"};
}

CommandResult run_python(const std::string& args) {
  return run_command(std::string(HOIDINI_PYTHON) + " " + args);
}

std::string flatten_command(const std::string& src, const std::string& dst) {
  return std::string(HOIDINI_SOURCE_DIR) + "/scripts/grab_flatten.py " + src + " " + dst;
}

std::string twin_command(const std::string& args) {
  return std::string(HOIDINI_REFERENCE_DIR) + "/twin_grab.py " + args;
}

GrabCase make_grab_case(const std::string& name, const std::string& object, const std::string& intent,
                        const std::vector<std::string>& args) {
  const std::string dir = work_dir("grab_" + name);
  std::filesystem::remove_all(dir + "/flat");
  std::vector<std::string> a = {"case", dir, "--object", object, "--intent", intent};
  a.insert(a.end(), args.begin(), args.end());
  GrabCase c{dir, "s1/" + object + "_" + intent + "_1", "", dir + "/flat",
             run_twin("twin_grab.py", a, "grab_" + name)};
  c.raw = dir + "/raw/" + c.id + ".npz";
  const CommandResult r = run_python(flatten_command(dir + "/raw", c.flat_dir));
  HOI_CHECK(r.code == 0, "grab_flatten.py failed: ", r.out);
  return c;
}

}  // namespace hoidini::test
