#include "geometry/sealed_files.h"

#include <assimp/MemoryIOWrapper.h>

namespace hoidini::geometry {

namespace {

class SealedIOSystem : public Assimp::IOSystem {
 public:
  explicit SealedIOSystem(const SealedFiles& files) : files_(files) {}
  bool Exists(const char* name) const override { return files_.find(name).has_value(); }
  char getOsSeparator() const override { return '/'; }
  Assimp::IOStream* Open(const char* name, const char* mode) override {
    const std::string m = mode ? mode : "rb";
    if (m.find('w') != std::string::npos || m.find('a') != std::string::npos) return nullptr;  // read only
    const auto bytes = files_.find(name);
    if (!bytes) return nullptr;
    return new Assimp::MemoryIOStream(reinterpret_cast<const uint8_t*>(bytes->data()), bytes->size(), false);
  }
  void Close(Assimp::IOStream* stream) override { delete stream; }

 private:
  SealedFiles files_;  // a copy of the map of views: the bytes stay the caller's
};

}  // namespace

std::string SealedFiles::base_name(const std::string& name) {
  const size_t cut = name.find_last_of("/\\:");
  return cut == std::string::npos ? name : name.substr(cut + 1);
}

void SealedFiles::add(const std::string& name, std::string_view bytes) { files_[base_name(name)] = bytes; }

std::optional<std::string_view> SealedFiles::find(const std::string& name) const {
  const auto it = files_.find(base_name(name));
  if (it == files_.end()) return std::nullopt;
  return it->second;
}

Assimp::IOSystem* SealedFiles::io() const { return new SealedIOSystem(*this); }

}  // namespace hoidini::geometry
