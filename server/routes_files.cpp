// Files (docs/http-api.md#results, #meshes): GET /v1/jobs/{id}/samples/{k}.json|.glb (k = 0, 1, ...,
// or 0_phase0 / 0_phase1 with keepPhases), GET /v1/jobs/{id}/losses.csv, GET /v1/jobs/{id}/run.json,
// POST /v1/meshes (a raw body, or a form with the `mesh` and the `files` it refers to), GET
// /v1/meshes/{id}.
#include <filesystem>

#include "geometry/sealed_files.h"
#include "io/read_file.h"
#include "service.h"

namespace hoidini::server {

using nlohmann::json;
using detail::concat;

namespace {

constexpr size_t kMaxCompanions = 16;  // files sent with a mesh (an MTL and its images)

// The mesh format of an upload: ?format=, else the Content-Type, else the multipart file's extension.
std::string upload_format(const httplib::Request& req, const std::string& filename) {
  if (req.has_param("format")) return req.get_param_value("format");
  static const std::map<std::string, std::string> kTypes = {
      {"model/obj", "obj"}, {"model/stl", "stl"}, {"application/sla", "stl"},
      {"model/x-ply", "ply"}, {"application/ply", "ply"}, {"model/ply", "ply"}, {"model/off", "off"},
      {"model/gltf-binary", "glb"}, {"model/gltf+json", "gltf"}};
  std::string type = req.get_header_value("Content-Type");
  type = type.substr(0, type.find(';'));
  if (auto it = kTypes.find(type); it != kTypes.end()) return it->second;
  const std::string ext = std::filesystem::path(filename).extension().string();
  std::string lower;
  for (char c : ext.empty() ? ext : ext.substr(1)) lower += char(std::tolower(static_cast<unsigned char>(c)));
  return lower;
}

}  // namespace

void Service::install_file_routes() {
  const std::string job = R"(/v1/jobs/([a-z0-9][a-z0-9-]{1,63}))";
  // The result of a SUCCEEDED job: one of its files, with an ETag of its content.
  const auto serve_result = [this](const httplib::Request& req, httplib::Response& res, const std::string& file,
                                   const std::string& type, const std::string& download_name) {
    const std::shared_ptr<Job> j = job_or_404(req.matches[1], res);
    if (!j) return;
    {
      std::lock_guard lock(j->mutex);
      if (j->state != JobState::Succeeded)
        return reply_error(res, {400, "JOB_NOT_SUCCEEDED", concat("Job '", j->id, "' is ", state_name(j->state),
                                                                  "; results exist once it has SUCCEEDED")});
    }
    std::optional<std::string> bytes = io::read_file(store_.result_path(j->id, file));
    if (!bytes) return reply_error(res, {404, "RESULT_NOT_FOUND", "The job has no " + file});
    if (!download_name.empty()) res.set_header("Content-Disposition", "attachment; filename=\"" + download_name + "\"");
    reply_bytes(req, res, std::move(*bytes), type, "private, max-age=3600");
  };
  http_.Get(job + R"(/samples/(\d{1,4}(?:_phase[01])?)\.(json|glb))",
            handle("/v1/jobs/{id}/samples/{k}", [serve_result](const httplib::Request& req, httplib::Response& res) {
    const std::string k = req.matches[2], ext = req.matches[3];
    const std::string file = "sample_" + k + "." + ext;
    serve_result(req, res, file, ext == "glb" ? "model/gltf-binary" : "application/json",
                 req.matches[1].str() + "_" + file);
  }));
  http_.Get(job + "/losses.csv", handle("/v1/jobs/{id}/losses.csv", [serve_result](const httplib::Request& req, httplib::Response& res) {
    serve_result(req, res, "losses.csv", "text/csv", req.matches[1].str() + "_losses.csv");
  }));

  http_.Get(job + "/run.json", handle("/v1/jobs/{id}/run.json", [serve_result](const httplib::Request& req, httplib::Response& res) {
    serve_result(req, res, "run.json", "application/json", "");
  }));

  http_.Post("/v1/meshes", handle("/v1/meshes", [this](const httplib::Request& req, httplib::Response& res) {
    std::string bytes = req.body, filename, field = "body";
    std::map<std::string, std::string> companions;  // a form's `files`: an OBJ's MTL and images
    if (req.is_multipart_form_data()) {
      if (!req.has_file("mesh"))
        return reply_error(res, {400, "INVALID_MESH", "The form has no 'mesh' file", {{"mesh", "is required"}}});
      const httplib::MultipartFormData f = req.get_file_value("mesh");
      bytes = f.content, filename = f.filename, field = "mesh";
      const auto [first, last] = req.files.equal_range("files");
      for (auto it = first; it != last; ++it) {
        const std::string name = geometry::SealedFiles::base_name(it->second.filename);
        if (!valid_companion_name(name))
          return reply_error(res, {400, "INVALID_MESH", "A file of the form has a name that cannot be used",
                                   {{"files", "names must be 1-128 of A-Z a-z 0-9 . _ - and space, not starting with a dot"}}});
        if (companions.size() >= kMaxCompanions)
          return reply_error(res, {400, "INVALID_MESH", "Too many files", {{"files", concat("at most ", kMaxCompanions, " files")}}});
        companions[name] = it->second.content;
      }
    }
    const std::string format = upload_format(req, filename);
    const std::vector<std::string>& formats = geometry::mesh_formats();
    if (std::find(formats.begin(), formats.end(), format) == formats.end()) {
      std::string list;
      for (const std::string& x : formats) list += (list.empty() ? "" : ", ") + x;
      return reply_error(res, {415, "UNSUPPORTED_MEDIA_TYPE",
                               "Say the mesh's format with ?format=, a model/* Content-Type or the file's extension",
                               {{"format", "must be one of " + list + (format.empty() ? "" : ", got '" + format + "'")}}});
    }
    geometry::Units units = geometry::Units::Auto;
    if (req.has_param("units")) {
      const auto u = api::parse_units(req.get_param_value("units"));
      if (!u) return reply_error(res, {400, "INVALID_ARGUMENT", "Bad units", {{"units", "must be one of auto, metres, centimetres, millimetres"}}});
      units = *u;
    }
    if (bytes.empty()) return reply_error(res, {400, "INVALID_MESH", "The mesh is empty", {{field, "is empty"}}});
    int64_t total = static_cast<int64_t>(bytes.size());
    for (const auto& [name, content] : companions) total += static_cast<int64_t>(content.size());
    if (total > config_.queue.request_limits.max_mesh_bytes)
      return reply_error(res, {413, "MESH_TOO_LARGE", concat("The mesh is larger than the limit of ",
                                                             config_.queue.request_limits.max_mesh_bytes, " bytes")});
    try {
      reply_json(res, 200, meshes_.put(bytes, format, units, companions));
      queue_.expire_meshes();
    } catch (const std::exception& e) {  // the loader's one-line reason (unreadable, empty, not finite, size)
      reply_error(res, {400, "INVALID_MESH", std::string("The mesh cannot be used: ") + e.what(), {{field, e.what()}}});
    }
  }));
  http_.Get(R"(/v1/meshes/([a-z0-9][a-z0-9-]{1,63}))", handle("/v1/meshes/{id}", [this](const httplib::Request& req, httplib::Response& res) {
    const auto d = meshes_.describe(req.matches[1]);
    if (!d) return reply_error(res, {404, "MESH_NOT_FOUND", "No mesh '" + req.matches[1].str() + "'"});
    reply_json(res, 200, *d);
  }));
}

}  // namespace hoidini::server
