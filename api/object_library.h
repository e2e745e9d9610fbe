// The object library (assets/objects, installed as share/hoidini/objects: <name>.ply files listed in
// index.json, made by tools/make_objects, metres, Z up), read once with every mesh loaded; read-only
// afterwards, so concurrent jobs share it.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "geometry/mesh.h"

namespace hoidini::api {

// One entry of index.json.
struct LibraryObject {
  std::string name;
  std::string kind;         // what it is, for prompts and actions ("mug" for the tall_mug)
  std::string description;  // a phrase for people ("ceramic mug with a ring handle")
  std::string file;         // the mesh file, relative to the library's folder
  std::array<double, 3> dimensions_m{};
  bool held_out = false;    // kept out of training data: evaluation's unseen shapes
};

class ObjectLibrary {
 public:
  // Reads dir/index.json and loads every mesh it lists. Throws Error naming the file at fault.
  static ObjectLibrary open(const std::string& dir);

  // In index.json's order.
  const std::vector<LibraryObject>& objects() const { return objects_; }
  // The entry, or null for an unknown name.
  const LibraryObject* find(const std::string& name) const;
  // The entry; an unknown name throws Error listing the available ones.
  const LibraryObject& at(const std::string& name) const;
  // The loaded mesh of a library object (at()'s errors).
  const geometry::Mesh& mesh(const std::string& name) const;
  // Its file's path (at()'s errors).
  std::string path(const std::string& name) const;
  // "mug, bottle, ...": the names, for messages.
  std::string names() const;

 private:
  std::string dir_;
  std::vector<LibraryObject> objects_;
  std::vector<geometry::Mesh> meshes_;  // parallel to objects_
};

// Whether a command-line object argument names a mesh file rather than a library object: it has a
// '/' or ends in a mesh format's extension (geometry::mesh_formats()).
bool looks_like_mesh_path(const std::string& path_or_name);

}  // namespace hoidini::api
