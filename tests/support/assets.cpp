#include "support/assets.h"

#include "body/builtin_body.h"

namespace hoidini::test {

std::string source_dir() { return HOIDINI_SOURCE_DIR; }
std::string builtin_body_file() { return source_dir() + "/assets/body/builtin_body.safetensors"; }
std::string library_dir() { return source_dir() + "/assets/objects"; }
std::string library_mesh_file(const std::string& name) { return library_dir() + "/" + name + ".ply"; }
std::string embedded_model_file() { return source_dir() + "/models/embedded.safetensors"; }

const body::BodyModel& builtin_body() {
  static const body::BodyModel m = body::load_builtin_body(builtin_body_file());
  return m;
}

}  // namespace hoidini::test
