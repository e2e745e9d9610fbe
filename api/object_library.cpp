#include "object_library.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "geometry/mesh_io.h"
#include "nn/check.h"

namespace hoidini::api {

namespace {

nlohmann::json read_index() {
  const std::string path = object_library_dir() + "/index.json";
  std::ifstream in(path);
  HOI_CHECK(in, path, ": cannot read the object library's index");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    HOI_FAIL(path, ": ", e.what());
  }
}

// An index entry's fields; Error naming the index when one is missing.
LibraryObject library_entry(const nlohmann::json& o) {
  try {
    return {o.at("name").get<std::string>(), o.at("kind").get<std::string>(), o.at("file").get<std::string>(),
            o.at("held_out").get<bool>()};
  } catch (const nlohmann::json::exception& e) {
    HOI_FAIL(object_library_dir(), "/index.json: ", e.what());
  }
}

}  // namespace

std::string object_library_dir() {
  const char* env = std::getenv("HOIDINI_OBJECTS");
  return env && *env ? env : HOIDINI_OBJECTS_DEFAULT;
}

std::vector<LibraryObject> library_objects() {
  const nlohmann::json index = read_index();
  HOI_CHECK(index.contains("objects") && index["objects"].is_array(), object_library_dir(),
            "/index.json: no \"objects\" list");
  std::vector<LibraryObject> objects;
  for (const auto& o : index["objects"]) objects.push_back(library_entry(o));
  return objects;
}

std::vector<std::string> library_object_names() {
  std::vector<std::string> names;
  for (const LibraryObject& o : library_objects()) names.push_back(o.name);
  return names;
}

LibraryObject library_object(const std::string& name) {
  const std::vector<LibraryObject> objects = library_objects();
  std::string available;
  for (const LibraryObject& o : objects) {
    if (o.name == name) return o;
    available += (available.empty() ? "" : ", ") + o.name;
  }
  HOI_FAIL("unknown object '", name, "' (available: ", available, ")");
}

std::string library_object_path(const std::string& name) {
  return object_library_dir() + "/" + library_object(name).file;
}

std::string object_mesh_path(const std::string& object) {
  bool path = object.find('/') != std::string::npos;
  const std::string ext = std::filesystem::path(object).extension().string();
  for (const std::string& f : geometry::mesh_formats()) path = path || ext == "." + f;
  return path ? object : library_object_path(object);
}

}  // namespace hoidini::api
