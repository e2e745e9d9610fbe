// A sealed set of named files in memory, for meshes that arrive as bytes (an upload: a mesh and the
// files it refers to, an OBJ's MTL and its images). assimp reads through it (SealedFiles::io) and the
// texture reader looks names up in it: a name is matched by its base name alone (folders, "./",
// "..", drive letters and backslashes dropped), and a name not in the set does not exist, so nothing
// a file says can reach the filesystem. The bytes are not copied: the caller keeps them alive.
#pragma once

#include <assimp/IOSystem.hpp>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace hoidini::geometry {

class SealedFiles {
 public:
  void add(const std::string& name, std::string_view bytes);
  std::optional<std::string_view> find(const std::string& name) const;
  // An IOSystem over the set, for Assimp::Importer::SetIOHandler (which takes ownership).
  Assimp::IOSystem* io() const;
  // "a/b\\c.png" -> "c.png".
  static std::string base_name(const std::string& name);

 private:
  std::map<std::string, std::string_view> files_;
};

}  // namespace hoidini::geometry
