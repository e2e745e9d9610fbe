#include "mesh_store.h"

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "hash.h"
#include "job_store.h"
#include "io/read_file.h"
#include "nn/atomic_file.h"
#include "nn/check.h"

namespace hoidini::server {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Companions = std::map<std::string, std::string>;

std::string mesh_id(const std::string& bytes, const Companions& companions, const std::string& format,
                    geometry::Units units) {
  uint64_t h = api::fnv1a64(bytes);
  for (const auto& [name, content] : companions) h = api::fnv1a64(content, api::fnv1a64(name, h));
  std::string id = api::hex64(h) + "-" + format;
  if (units != geometry::Units::Auto) id += std::string("-") + geometry::units_name(units);
  return id;
}

// Marks the mesh as used now (its description's mtime); a mesh removed meanwhile is left alone.
void touch(const std::string& path) {
  std::error_code ec;
  fs::last_write_time(path, fs::file_time_type::clock::now(), ec);
}

void write_bytes(const std::string& path, const std::string& bytes) {
  nn::write_file_atomically(path, [&](std::ostream& o) { o.write(bytes.data(), std::streamsize(bytes.size())); });
}

}  // namespace

json mesh_description(const std::string& id, const api::MeshObject& m, int64_t size_bytes) {
  const geometry::Mesh& mesh = m.loaded.mesh;
  const geometry::Bounds b = geometry::bounds(mesh);
  const geometry::Vec3d size = b.size();
  return {{"id", id},
          {"name", "meshes/" + id},
          {"format", m.loaded.format},
          {"sizeBytes", std::to_string(size_bytes)},
          {"vertices", mesh.num_vertices()},
          {"faces", mesh.num_faces()},
          {"boundsMin", {b.lo[0], b.lo[1], b.lo[2]}},
          {"boundsMax", {b.hi[0], b.hi[1], b.hi[2]}},
          {"sizeMetres", {size[0], size[1], size[2]}},
          {"units", geometry::units_name(m.loaded.units)},
          {"scale", m.loaded.scale},
          {"unitsNote", m.loaded.units_note.empty() ? json(nullptr) : json(m.loaded.units_note)},
          {"yUpConverted", m.loaded.converted_y_up},
          {"textures", m.loaded.appearance.images.size()},
          {"textureNotes", m.loaded.appearance_notes}};
}

MeshStore::MeshStore(std::string dir, geometry::MeshLimits limits) : dir_(std::move(dir)), limits_(limits) {}

bool valid_companion_name(const std::string& name) {
  return !name.empty() && name.size() <= 128 && name[0] != '.' &&
         std::all_of(name.begin(), name.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-' || c == ' '; });
}

json MeshStore::put(const std::string& bytes, const std::string& format, geometry::Units units,
                    const Companions& companions) {
  for (const auto& [name, content] : companions) HOI_CHECK(valid_companion_name(name), "mesh store: bad file name '", name, "'");
  const std::string id = mesh_id(bytes, companions, format, units);
  if (auto d = describe(id)) {
    touch(dir_ + "/" + id + ".json");
    return *d;
  }
  geometry::MeshLoadOptions options;
  options.limits = limits_;
  options.units = units;
  std::shared_ptr<const api::MeshObject> m = api::mesh_object_from_memory(bytes, format, id, options, companions);
  int64_t size = static_cast<int64_t>(bytes.size());
  for (const auto& [name, content] : companions) size += static_cast<int64_t>(content.size());
  const json d = mesh_description(id, *m, size);
  json meta = d;
  meta["requestedUnits"] = geometry::units_name(units);
  // The files first, the description last: a description always has its mesh.
  if (!companions.empty()) fs::create_directories(dir_ + "/" + id + ".files");
  for (const auto& [name, content] : companions) write_bytes(dir_ + "/" + id + ".files/" + name, content);
  write_bytes(dir_ + "/" + id + ".bin", bytes);
  write_bytes(dir_ + "/" + id + ".json", meta.dump(1) + "\n");
  std::lock_guard lock(mutex_);
  loaded_[id] = std::move(m);
  return d;
}

std::optional<json> MeshStore::describe(const std::string& id) const {
  if (!valid_id(id)) return std::nullopt;
  const std::optional<std::string> text = io::read_file(dir_ + "/" + id + ".json");
  if (!text) return std::nullopt;
  json meta = json::parse(*text, nullptr, false);
  if (!meta.is_object()) return std::nullopt;
  meta.erase("requestedUnits");
  return meta;
}

std::shared_ptr<const api::MeshObject> MeshStore::get(const std::string& id) const {
  if (!valid_id(id)) return nullptr;
  {
    std::lock_guard lock(mutex_);
    if (auto it = loaded_.find(id); it != loaded_.end()) {
      touch(dir_ + "/" + id + ".json");
      return it->second;
    }
  }
  const std::optional<std::string> meta_text = io::read_file(dir_ + "/" + id + ".json"),
                                   bytes = io::read_file(dir_ + "/" + id + ".bin");
  if (!meta_text || !bytes) return nullptr;
  const json meta = json::parse(*meta_text, nullptr, false);
  if (!meta.is_object() || !meta.contains("format")) return nullptr;
  geometry::MeshLoadOptions options;
  options.limits = limits_;
  options.units = api::parse_units(meta.value("requestedUnits", "auto")).value_or(geometry::Units::Auto);
  try {
    Companions companions;
    std::error_code ec;
    for (const auto& f : fs::directory_iterator(dir_ + "/" + id + ".files", ec)) {
      companions[f.path().filename().string()] = io::read_file_or_fail(f.path().string(), "stored mesh's file");
    }
    auto m = api::mesh_object_from_memory(*bytes, meta["format"].get<std::string>(), id, options, companions);
    std::lock_guard lock(mutex_);
    touch(dir_ + "/" + id + ".json");
    return loaded_[id] = std::move(m);
  } catch (const std::exception&) {
    return nullptr;  // a stored mesh that no longer loads (a changed loader): as if unknown
  }
}

std::vector<std::string> MeshStore::expire(double ttl_s, const std::set<std::string>& in_use) {
  const auto now = fs::file_time_type::clock::now();
  const auto ttl = std::chrono::duration_cast<fs::file_time_type::duration>(std::chrono::duration<double>(ttl_s));
  std::vector<std::string> removed;
  std::lock_guard lock(mutex_);
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir_, ec)) {
    const fs::path& p = entry.path();
    if (p.extension() != ".json") continue;
    const std::string id = p.stem().string();
    if (!valid_id(id) || in_use.count(id)) continue;
    std::error_code time_ec;
    const auto used = fs::last_write_time(p, time_ec);
    if (time_ec || used + ttl > now) continue;
    // The description first: without it the mesh is unknown, whatever is left of its files.
    fs::remove(p, time_ec);
    fs::remove(dir_ + "/" + id + ".bin", time_ec);
    fs::remove_all(dir_ + "/" + id + ".files", time_ec);
    loaded_.erase(id);
    removed.push_back(id);
  }
  return removed;
}

}  // namespace hoidini::server
