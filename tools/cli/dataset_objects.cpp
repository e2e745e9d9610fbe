#include "dataset_objects.h"

#include <filesystem>

#include "nn/check.h"

namespace hoidini::cli {

namespace fs = std::filesystem;

std::string dataset_object_path(const api::ObjectLibrary& objects, const std::string& dataset_dir,
                                const std::string& object) {
  if (objects.find(object)) return objects.path(object);
  const fs::path p = fs::path(object).is_absolute() ? fs::path(object) : fs::path(dataset_dir) / object;
  HOI_CHECK(fs::is_regular_file(p), "object '", object, "' is neither a library object nor a mesh file (",
            p.string(), ")");
  return p.string();
}

api::ObjectRequest dataset_object(const api::ObjectLibrary& objects, const std::string& dataset_dir,
                                  const std::string& object) {
  api::ObjectRequest o;
  if (objects.find(object))
    o.library = object;
  else
    o.mesh = api::load_mesh_object(dataset_object_path(objects, dataset_dir, object));
  return o;
}

}  // namespace hoidini::cli
