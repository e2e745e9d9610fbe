#include "object_library.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "geometry/mesh_io.h"
#include "nn/check.h"

namespace hoidini::api {

namespace {

nlohmann::json read_index(const std::string& path) {
  std::ifstream in(path);
  HOI_CHECK(in, path, ": cannot read the object library's index");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    HOI_FAIL(path, ": ", e.what());
  }
}

// An index entry's fields; Error naming the index when one is missing or mistyped.
LibraryObject library_entry(const nlohmann::json& o, const std::string& index) {
  try {
    return {o.at("name").get<std::string>(),
            o.at("kind").get<std::string>(),
            o.value("description", std::string()),
            o.at("file").get<std::string>(),
            o.value("dimensions_m", std::array<double, 3>{}),
            o.at("held_out").get<bool>()};
  } catch (const nlohmann::json::exception& e) {
    HOI_FAIL(index, ": ", e.what());
  }
}

}  // namespace

ObjectLibrary ObjectLibrary::open(const std::string& dir) {
  const std::string index = dir + "/index.json";
  const nlohmann::json j = read_index(index);
  HOI_CHECK(j.contains("objects") && j["objects"].is_array(), index, ": no \"objects\" list");
  ObjectLibrary lib;
  lib.dir_ = dir;
  for (const auto& o : j["objects"]) {
    lib.objects_.push_back(library_entry(o, index));
    lib.meshes_.push_back(geometry::load_mesh(dir + "/" + lib.objects_.back().file).mesh);
  }
  return lib;
}

const LibraryObject* ObjectLibrary::find(const std::string& name) const {
  for (const LibraryObject& o : objects_)
    if (o.name == name) return &o;
  return nullptr;
}

const LibraryObject& ObjectLibrary::at(const std::string& name) const {
  const LibraryObject* o = find(name);
  HOI_CHECK(o, "unknown object '", name, "' (available: ", names(), ")");
  return *o;
}

const geometry::Mesh& ObjectLibrary::mesh(const std::string& name) const {
  return meshes_[&at(name) - objects_.data()];
}

std::string ObjectLibrary::path(const std::string& name) const { return dir_ + "/" + at(name).file; }

std::string ObjectLibrary::names() const {
  std::string s;
  for (const LibraryObject& o : objects_) s += (s.empty() ? "" : ", ") + o.name;
  return s;
}

bool looks_like_mesh_path(const std::string& object) {
  bool path = object.find('/') != std::string::npos;
  const std::string ext = std::filesystem::path(object).extension().string();
  for (const std::string& f : geometry::mesh_formats()) path = path || ext == "." + f;
  return path;
}

}  // namespace hoidini::api
