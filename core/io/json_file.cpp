#include "io/json_file.h"

#include <fstream>
#include <sstream>

#include "nn/check.h"

namespace hoidini::io {

nlohmann::json read_json_file(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  HOI_CHECK(in, path, ": cannot open the ", what);
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::parse_error& e) {
    HOI_FAIL(path, ": invalid JSON (", e.what(), ")");
  }
}

}  // namespace hoidini::io
