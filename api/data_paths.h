// Where the binaries find their data, relative to their own location, so that an installed or moved
// tree works and no source path is compiled in. The installed tree (`cmake --install`):
//   <prefix>/bin/hoidini
//   <prefix>/share/hoidini/models/embedded.safetensors     the default model
//   <prefix>/share/hoidini/models/action_classifier.safetensors  the realism metrics' classifier
//   <prefix>/share/hoidini/body/builtin_body.safetensors   the built-in body
//   <prefix>/share/hoidini/objects/index.json + meshes      the object library
//   <prefix>/share/hoidini/scripts/                         helper scripts (plot_training.py)
//   <prefix>/share/hoidini/web/                             the web page hoidini-server serves (client/web)
// The build tree has the same shape (build/bin, build/share/hoidini, linked to the sources by CMake).
// Each item, first found wins: the caller's explicit value (a flag); its environment variable
// ($HOIDINI_MODEL, $HOIDINI_BUILTIN_BODY, $HOIDINI_OBJECTS, $HOIDINI_WEB, $HOIDINI_CLASSIFIER);
// <data dir>/<item>, the data dir being the caller's, else $HOIDINI_DATA_DIR, else <directory of the
// running executable>/../share/hoidini (the install's bin and data dirs decide the relative path;
// CMakeLists.txt).
// Nothing is checked here: a missing file is reported by whoever opens it, naming the path.
#pragma once

#include <string>

namespace hoidini::api {

struct DataOverrides {
  std::string data_dir{}, model{}, body{}, objects{}, web{};  // empty: not given
};

struct DataPaths {
  std::string data_dir;  // the folder the items not overridden come from
  std::string model, body, objects, scripts, web, classifier;
  bool classifier_named = false;  // by $HOIDINI_CLASSIFIER: must exist (the default may be absent)
};

DataPaths resolve_data_paths(const DataOverrides& overrides = {});

// The running executable's absolute path (/proc/self/exe). Throws Error when it cannot be read.
std::string executable_path();

}  // namespace hoidini::api
