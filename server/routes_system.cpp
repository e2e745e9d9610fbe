// GET /healthz, /readyz, /metrics, /v1/info, /v1/objects, /v1/objects/{name}.glb (docs/http-api.md#system).
#include "glb_writer.h"
#include "log.h"
#include "service.h"

namespace hoidini::server {

using nlohmann::json;
using detail::concat;

json Service::info() const {
  const api::JsonRequestLimits& l = config_.queue.request_limits;
  json formats = json::array();
  for (const std::string& f : geometry::mesh_formats()) formats.push_back(f);
  return {{"version", HOIDINI_VERSION},
          {"ready", ready_.load()},
          {"draining", draining_.load()},
          {"model", ready_.load() ? json(model_name_) : json(nullptr)},
          {"profile", ready_.load() ? json(generator_->model().embedded() ? "embedded" : "paper") : json(nullptr)},
          {"workers", config_.queue.workers},
          {"threadsPerJob", config_.queue.threads_per_job},
          {"queueCapacity", config_.queue.capacity},
          {"queued", queue_.queued()},
          {"running", queue_.busy()},
          {"authRequired", !config_.api_keys.empty()},
          {"limits",
           {{"maxPromptBytes", l.max_prompt_bytes},
            {"maxFrames", l.max_frames},
            {"maxSamples", l.max_samples},
            {"maxDnoSteps", l.max_dno_steps},
            {"maxMeshBytes", std::to_string(l.max_mesh_bytes)},
            {"maxBodyBytes", std::to_string(config_.max_body_bytes)},
            {"maxStreams", config_.max_streams},
            {"jobTimeoutSeconds", config_.queue.job_timeout_s},
            {"meshFormats", formats}}},
          {"retention",
           {{"ttl", concat(int64_t(config_.queue.retention_s), "s")},
            {"maxJobs", config_.queue.retention_jobs},
            {"tombstoneTtl", concat(int64_t(config_.queue.tombstone_s), "s")},
            {"meshTtl", concat(int64_t(config_.queue.mesh_retention_s), "s")},
            {"maxBytes", std::to_string(config_.queue.retention_bytes)}}}};
}

void Service::install_system_routes() {
  // Liveness: no lock, no worker, no disk.
  http_.Get("/healthz", handle("/healthz", [](const httplib::Request&, httplib::Response& res) {
    reply_json(res, 200, {{"status", "SERVING"}});
  }, true));
  http_.Get("/readyz", handle("/readyz", [this](const httplib::Request&, httplib::Response& res) {
    if (ready_ && !draining_) return reply_json(res, 200, {{"status", "SERVING"}});
    res.set_header("Retry-After", "5");
    reply_json(res, 503, {{"status", "NOT_SERVING"}, {"reason", draining_ ? "DRAINING" : "STARTING"}});
  }, true));
  http_.Get("/metrics", handle("/metrics", [this](const httplib::Request&, httplib::Response& res) {
    // Sent as it is: through set_content httplib gzips any text/* body the client accepts gzip for
    // (Prometheus and hey do), at level 6, which took half of this answer's time (decisions.md
    // "Metrics uncompressed"); a sized content provider is never compressed.
    auto text = std::make_shared<const std::string>(metrics_.serialize());
    res.status = 200;
    res.set_content_provider(text->size(), "text/plain; version=0.0.4; charset=utf-8",
                             [text](size_t offset, size_t length, httplib::DataSink& sink) {
                               return sink.write(text->data() + offset, length);
                             });
  }, config_.metrics_public));
  http_.Get("/v1/info", handle("/v1/info", [this](const httplib::Request&, httplib::Response& res) {
    reply_json(res, 200, info());
  }));
  http_.Get("/v1/objects", handle("/v1/objects", [this](const httplib::Request&, httplib::Response& res) {
    if (!ready_) return reply_error(res, {503, "NOT_READY", "The model and object library are still loading", {}, 5});
    json objects = json::array();
    for (const api::LibraryObject& o : generator_->objects().objects())
      objects.push_back({{"name", o.name},
                         {"kind", o.kind},
                         {"description", o.description},
                         {"dimensionsMetres", o.dimensions_m},
                         {"heldOut", o.held_out}});
    reply_json(res, 200, {{"objects", objects}});
  }));
  // A library object's mesh for viewers: metres, in glTF's frame (Y up), at its rest pose.
  http_.Get(R"(/v1/objects/([a-z0-9_]{1,64})\.glb)", handle("/v1/objects/{name}.glb", [this](const httplib::Request& req, httplib::Response& res) {
    if (!ready_) return reply_error(res, {503, "NOT_READY", "The model and object library are still loading", {}, 5});
    const std::string name = req.matches[1];
    if (!generator_->objects().find(name))
      return reply_error(res, {404, "OBJECT_NOT_FOUND", "No library object '" + name + "' (GET /v1/objects lists them)"});
    const std::vector<uint8_t> glb = api::encode_static_glb({{name, generator_->objects().mesh(name), {0.35, 0.55, 0.85, 1.0}}});
    reply_bytes(req, res, std::string(glb.begin(), glb.end()), "model/gltf-binary", "public, max-age=86400");
  }));
}

}  // namespace hoidini::server
