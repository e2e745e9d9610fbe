// The built-in object library (assets/objects: <name>.ply files listed in index.json, made by
// tools/make_objects), looked up by name.
#pragma once

#include <string>
#include <vector>

namespace hoidini::api {

// $HOIDINI_OBJECTS when set, else the source tree's assets/objects (compiled in).
std::string object_library_dir();
// One entry of index.json.
struct LibraryObject {
  std::string name;
  std::string kind;       // what it is, for prompts and actions ("mug" for the tall_mug)
  std::string file;       // the mesh file, relative to object_library_dir()
  bool held_out = false;  // kept out of training data: evaluation's unseen shapes
};
// The objects index.json lists, in its order. Throws Error when the index is missing or broken.
std::vector<LibraryObject> library_objects();
// Their names.
std::vector<std::string> library_object_names();
// The entry of a library object; an unknown name throws Error listing the available ones.
LibraryObject library_object(const std::string& name);
// The mesh file of a library object; an unknown name throws Error listing the available ones.
std::string library_object_path(const std::string& name);
// A mesh path as given (it has a '/' or a mesh format's extension), else the library object's file.
std::string object_mesh_path(const std::string& path_or_name);

}  // namespace hoidini::api
