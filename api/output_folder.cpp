#include "output_folder.h"

#include <unistd.h>

#include <filesystem>
#include <regex>
#include <set>

#include "nn/atomic_file.h"
#include "nn/check.h"

namespace hoidini::api {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Files = std::vector<std::pair<std::string, std::string>>;  // name, bytes

// An earlier run's sample files that this run did not write (more samples, kept phases) would sit
// beside its own as if they belonged to it: they go, and nothing else in the folder is touched.
void remove_stale_samples(const fs::path& dir, const Files& written) {
  static const std::regex sample_file(R"(sample_[0-9]+(_phase[01])?\.(json|glb))");
  std::set<std::string> keep;
  for (const auto& f : written) keep.insert(f.first);
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && std::regex_match(name, sample_file) && !keep.count(name)) fs::remove(e.path(), ec);
  }
}

}  // namespace

void check_output_folder(const std::string& dir) {
  HOI_CHECK(!dir.empty(), "no output folder given");
  const fs::path p(dir);
  if (fs::exists(p)) {
    HOI_CHECK(fs::is_directory(p), dir, ": exists and is not a directory");
    HOI_CHECK(access(p.c_str(), W_OK) == 0, dir, ": directory not writable");
    return;
  }
  const fs::path parent = p.has_parent_path() ? p.parent_path() : fs::path(".");
  HOI_CHECK(fs::is_directory(parent), dir, ": cannot create (no directory ", parent.string(), ")");
  HOI_CHECK(access(parent.c_str(), W_OK) == 0, dir, ": cannot create (", parent.string(), " not writable)");
}

json run_json(const GenerationResult& result, const json& timings) {
  json metrics = json::array();
  for (const SampleOutput& o : result.outputs) metrics.push_back({{"output", o.name}, {"metrics", o.json["metrics"]}});
  json run = result.provenance;
  run["metrics"] = metrics;
  run["timings"] = timings;
  return run;
}

std::vector<std::string> write_output_folder(const std::string& dir, const GenerationResult& result,
                                             const json& timings) {
  Files files;
  for (const SampleOutput& o : result.outputs) {
    // Invalid UTF-8 (a mesh file's name) is replaced rather than thrown on; valid text is unchanged.
    files.emplace_back(o.name + ".json", o.json.dump(-1, ' ', false, json::error_handler_t::replace) + "\n");
    files.emplace_back(o.name + ".glb", o.glb);
  }
  files.emplace_back("losses.csv", losses_csv(result.log));
  files.emplace_back("run.json", run_json(result, timings).dump(2, ' ', false, json::error_handler_t::replace) + "\n");

  const fs::path d(dir);
  const bool made_dir = !fs::exists(d);
  std::vector<std::string> written;
  try {
    if (made_dir) fs::create_directory(d);
    for (const auto& [name, bytes] : files) {
      const std::string path = (d / name).string();
      nn::write_file_atomically(path, [&](std::ostream& o) { o.write(bytes.data(), std::streamsize(bytes.size())); });
      written.push_back(path);
    }
  } catch (const std::exception& e) {
    std::error_code ec;
    for (const std::string& f : written) fs::remove(f, ec);
    if (made_dir) fs::remove(d, ec);
    HOI_FAIL(dir, ": cannot write the results (", e.what(), ")");
  }
  remove_stale_samples(d, files);
  return written;
}

}  // namespace hoidini::api
