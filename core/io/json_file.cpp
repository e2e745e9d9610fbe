#include "io/json_file.h"

#include "io/read_file.h"
#include "nn/check.h"

namespace hoidini::io {

nlohmann::json read_json_file(const std::string& path, const char* what) {
  const std::string text = read_file_or_fail(path, what);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    HOI_FAIL(path, ": invalid JSON (", e.what(), ")");
  }
}

}  // namespace hoidini::io
