// FNV-1a 64, the hash the provenance names model files and meshes by, as 16 hex digits.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace hoidini::api {

uint64_t fnv1a64(std::string_view bytes, uint64_t h = 0xcbf29ce484222325ull);
// Of a file's bytes; throws Error naming the file when it cannot be read.
uint64_t fnv1a64_file(const std::string& path);
// "%016x".
std::string hex64(uint64_t v);

}  // namespace hoidini::api
