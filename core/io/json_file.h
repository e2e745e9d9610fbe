// A JSON file read whole, with the file named in every error (core-internal: the public headers of
// core stay free of nlohmann, DESIGN.md 3).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace hoidini::io {

// Throws Error "<path>: cannot open the <what>" or "<path>: invalid JSON (...)".
nlohmann::json read_json_file(const std::string& path, const char* what = "file");

}  // namespace hoidini::io
