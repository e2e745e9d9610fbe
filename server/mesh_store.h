// Uploaded meshes (POST /v1/meshes), stored by content in <data>/meshes so that a page uploads once
// and submits many jobs ({"object": {"meshId": ID}}). A mesh is validated as the command line does
// (geometry::load_mesh_from_memory: readable, not empty, finite, within the limits, of a plausible
// size in metres or a recognised unit) before it is stored; its id is its bytes' FNV-1a hash, the
// format and the units asked for, so the same upload gives the same id. A mesh no job has used for
// the mesh retention (--mesh-retention) is removed (expire). Thread-safe.
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "generation_request.h"

namespace hoidini::server {

class MeshStore {
 public:
  MeshStore(std::string dir, geometry::MeshLimits limits);

  // Validates and stores the mesh with the files it refers to (`companions`, name -> bytes: an OBJ's
  // MTL and images, stored in <id>.files/; names checked by valid_companion_name); returns its
  // description (id, format, sizeBytes of all the files, vertices, faces, bounds in metres, units,
  // scale, unitsNote, textures). Throws hoidini::Error with the loader's message when the mesh is
  // refused (the caller answers 400 naming the field).
  nlohmann::json put(const std::string& bytes, const std::string& format, geometry::Units units,
                     const std::map<std::string, std::string>& companions = {});
  // The stored mesh as a request object, or null when no such id (or a malformed one).
  std::shared_ptr<const api::MeshObject> get(const std::string& id) const;
  std::optional<nlohmann::json> describe(const std::string& id) const;
  // Removes every stored mesh last used (stored, stored again, or resolved by get() for a job) over
  // ttl_s seconds ago, but those in `in_use`; returns the ids removed. The last use is the mtime of
  // <id>.json, so it survives a restart.
  std::vector<std::string> expire(double ttl_s, const std::set<std::string>& in_use);

 private:
  std::string dir_;
  geometry::MeshLimits limits_;
  mutable std::mutex mutex_;
  mutable std::map<std::string, std::shared_ptr<const api::MeshObject>> loaded_;
};

// A file name a mesh's companion may have: 1..128 of [A-Za-z0-9._ -], not starting with a dot.
bool valid_companion_name(const std::string& name);

// A mesh's description for the API (object sizes, the unit decision).
nlohmann::json mesh_description(const std::string& id, const api::MeshObject& m, int64_t size_bytes);

}  // namespace hoidini::server
