#include "body/builtin_body.h"

#include <filesystem>

#include "body/body_io.h"
#include "nn/check.h"

namespace hoidini::body {

BodyModel load_builtin_body(const std::string& path) {
  HOI_CHECK(std::filesystem::is_regular_file(path), "built-in body asset not found at '", path,
            "' (regenerate it with tools/make_body)");
  return load_body_model(path);
}

}  // namespace hoidini::body
