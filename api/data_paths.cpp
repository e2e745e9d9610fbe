#include "data_paths.h"

#include <cstdlib>
#include <filesystem>

#include "nn/check.h"

namespace hoidini::api {

namespace fs = std::filesystem;

namespace {

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v && *v ? v : "";
}

// The first non-empty of the values.
std::string first(std::initializer_list<std::string> values) {
  for (const std::string& v : values)
    if (!v.empty()) return v;
  return "";
}

}  // namespace

std::string executable_path() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  HOI_CHECK(!ec, "cannot find the running executable (/proc/self/exe: ", ec.message(), ")");
  return p.string();
}

DataPaths resolve_data_paths(const DataOverrides& o) {
  DataPaths p;
  p.data_dir = first({o.data_dir, env("HOIDINI_DATA_DIR")});
  if (p.data_dir.empty())  // HOIDINI_DATA_FROM_BIN: "../share/hoidini" for the default install dirs
    p.data_dir = (fs::path(executable_path()).parent_path() / HOIDINI_DATA_FROM_BIN).lexically_normal().string();
  const fs::path d(p.data_dir);
  p.model = first({o.model, env("HOIDINI_MODEL"), (d / "models" / "embedded.safetensors").string()});
  p.body = first({o.body, env("HOIDINI_BUILTIN_BODY"), (d / "body" / "builtin_body.safetensors").string()});
  p.objects = first({o.objects, env("HOIDINI_OBJECTS"), (d / "objects").string()});
  p.scripts = (d / "scripts").string();
  p.web = first({o.web, env("HOIDINI_WEB"), (d / "web").string()});
  p.classifier_named = !env("HOIDINI_CLASSIFIER").empty();
  p.classifier =
      first({env("HOIDINI_CLASSIFIER"), (d / "models" / "action_classifier.safetensors").string()});
  return p;
}

}  // namespace hoidini::api
