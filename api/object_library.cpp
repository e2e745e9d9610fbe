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

}  // namespace

std::string object_library_dir() {
  const char* env = std::getenv("HOIDINI_OBJECTS");
  return env && *env ? env : HOIDINI_OBJECTS_DEFAULT;
}

std::vector<std::string> library_object_names() {
  const nlohmann::json index = read_index();
  std::vector<std::string> names;
  HOI_CHECK(index.contains("objects") && index["objects"].is_array(), object_library_dir(),
            "/index.json: no \"objects\" list");
  for (const auto& o : index["objects"]) names.push_back(o.at("name").get<std::string>());
  return names;
}

std::string library_object_path(const std::string& name) {
  const nlohmann::json index = read_index();
  std::string available;
  for (const auto& o : index.at("objects")) {
    if (o.at("name") == name) return object_library_dir() + "/" + o.at("file").get<std::string>();
    available += (available.empty() ? "" : ", ") + o.at("name").get<std::string>();
  }
  HOI_FAIL("unknown object '", name, "' (available: ", available, ")");
}

std::string object_mesh_path(const std::string& object) {
  bool path = object.find('/') != std::string::npos;
  const std::string ext = std::filesystem::path(object).extension().string();
  for (const std::string& f : geometry::mesh_formats()) path = path || ext == "." + f;
  return path ? object : library_object_path(object);
}

}  // namespace hoidini::api
