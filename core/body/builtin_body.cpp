#include "body/builtin_body.h"

#include <cstdlib>
#include <filesystem>

#include "body/body_io.h"
#include "nn/check.h"

namespace hoidini::body {

std::string builtin_body_path() {
  if (const char* env = std::getenv("HOIDINI_BUILTIN_BODY"); env && *env) return env;
  return HOIDINI_BUILTIN_BODY_DEFAULT;
}

BodyModel load_builtin_body() {
  const std::string path = builtin_body_path();
  HOI_CHECK(std::filesystem::is_regular_file(path), "built-in body asset not found at '", path,
            "' (set HOIDINI_BUILTIN_BODY, or regenerate it with tools/make_body)");
  return load_body_model(path);
}

}  // namespace hoidini::body
