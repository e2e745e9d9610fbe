// The built-in object library (assets/objects: <name>.ply files listed in index.json, made by
// tools/make_objects), looked up by name.
#pragma once

#include <string>
#include <vector>

namespace hoidini::api {

// $HOIDINI_OBJECTS when set, else the source tree's assets/objects (compiled in).
std::string object_library_dir();
// The names index.json lists, in its order. Throws Error when the index is missing or broken.
std::vector<std::string> library_object_names();
// The mesh file of a library object; an unknown name throws Error listing the available ones.
std::string library_object_path(const std::string& name);
// A mesh path as given (it has a '/' or a mesh format's extension), else the library object's file.
std::string object_mesh_path(const std::string& path_or_name);

}  // namespace hoidini::api
