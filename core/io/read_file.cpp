#include "io/read_file.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "nn/check.h"

namespace hoidini::io {

std::optional<std::string> read_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return std::nullopt;  // ifstream opens folders on Linux
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream s;
  if (in.peek() != std::ifstream::traits_type::eof()) s << in.rdbuf();
  HOI_CHECK(!in.bad() && s, path, ": read failed");
  return std::move(s).str();
}

std::string read_file_or_fail(const std::string& path, const char* what) {
  std::optional<std::string> bytes = read_file(path);
  HOI_CHECK(bytes, path, ": cannot open the ", what);
  return std::move(*bytes);
}

}  // namespace hoidini::io
