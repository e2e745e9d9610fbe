#include "support/twin.h"

#include <cstdio>
#include <filesystem>

namespace hoidini::test {

std::string work_dir(const std::string& name) {
  const auto dir = std::filesystem::current_path() / "test_work" / name;
  std::filesystem::create_directories(dir);
  return dir.string();
}

nn::SafeTensorsFile run_twin(const std::string& script, const std::vector<std::string>& args,
                             const std::string& tag) {
  const std::string out = work_dir("twins") + "/" + tag + ".safetensors";
  const std::string log = out + ".log";
  std::string cmd = std::string(HOIDINI_PYTHON) + " " + HOIDINI_REFERENCE_DIR + "/" + script;
  for (const auto& a : args) cmd += " " + a;
  cmd += " --out " + out + " > " + log + " 2>&1";
  std::filesystem::remove(out);
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    std::string text;
    if (FILE* f = std::fopen(log.c_str(), "r")) {
      char buf[4096];
      size_t n;
      while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
      std::fclose(f);
    }
    throw Error("PyTorch twin failed (" + cmd + "):\n" + text);
  }
  return nn::SafeTensorsFile::read(out);
}

}  // namespace hoidini::test
