// hoidini-server's HTTP side (docs/http-api.md): cpp-httplib routes over the job queue, the mesh
// store and the metrics. HTTP threads never compute: they parse, validate (Generator::check, in
// milliseconds), queue and read. The routes are installed by the routes_*.cpp files; every handler
// runs inside handle(), which authenticates, times, counts and logs it and turns an exception into
// a 500 envelope. Lifecycle: bind() -> serve() on a thread -> load() (the model; /readyz says when)
// -> drain() on SIGTERM -> stop().
#pragma once

#include <httplib.h>

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "data_paths.h"
#include "generator.h"
#include "http_reply.h"
#include "job_queue.h"
#include "job_store.h"
#include "mesh_store.h"
#include "metrics.h"
#include "web_files.h"

namespace hoidini::server {

struct ServerConfig {
  std::string host = "127.0.0.1";
  int port = 8080;                        // 0: any free port
  std::string data_dir = "hoidini-data";  // jobs, results, meshes (job_store.h)
  api::DataOverrides assets;              // the model, body and library (api/data_paths.h)
  QueueConfig queue;
  int http_threads = 32;
  int max_streams = 16;                   // open event streams and long polls together
  int64_t max_body_bytes = int64_t{96} << 20;  // a request body (an inline 64 MiB mesh is 86 MiB of base64)
  double keep_alive_s = 2, read_timeout_s = 30, write_timeout_s = 30;
  double heartbeat_s = 15;                // an SSE comment when nothing else was sent
  double wait_cap_s = 60;                 // the longest :wait
  double shutdown_grace_s = 25;
  std::vector<std::string> api_keys;      // empty: no authentication
  bool metrics_public = false;            // /metrics without a key
  std::vector<std::string> cors_origins;  // origins allowed to call from a browser ("*": any)
  WebhookConfig webhooks;                 // off unless hosts are allowed
};

class Service {
 public:
  explicit Service(ServerConfig config);
  ~Service();

  // Binds the listening socket (before any model load, so /healthz answers at once); returns the
  // port. Throws Error when it cannot bind.
  int bind();
  // Accepts connections until stop(); blocks.
  void serve();
  // Loads the model, body and library and starts the workers; /readyz turns 200. Throws Error.
  void load();
  // SIGTERM: /readyz 503 DRAINING, submissions 503, streams end; running jobs get the grace period,
  // then stop and are rerun at the next start; waits for the workers.
  void drain();
  void stop();
  bool ready() const { return ready_.load(); }
  // The restore's warnings (unreadable records), for the start-up log.
  const std::vector<std::string>& restore_warnings() const { return restore_warnings_; }

 private:
  using Handler = std::function<void(const httplib::Request&, httplib::Response&)>;
  // Wraps a handler: auth (unless public), CORS, metrics under `route`, one log line, exceptions.
  httplib::Server::Handler handle(const std::string& route, Handler h, bool is_public = false, bool stream = false);
  bool authorized(const httplib::Request& req) const;
  void install_middleware();
  void install_system_routes();   // routes_system.cpp: health, ready, metrics, info, objects
  void install_job_routes();      // routes_jobs.cpp: create, get, list, cancel, delete, wait
  void create_job(const httplib::Request& req, httplib::Response& res);
  void list_jobs(const httplib::Request& req, httplib::Response& res);
  void wait_job(const httplib::Request& req, httplib::Response& res);
  void install_stream_routes();   // routes_stream.cpp: streamEvents
  void install_file_routes();     // routes_files.cpp: samples, losses, meshes
  void install_web_routes();      // routes_web.cpp: the web page (last: it takes the paths left)
  // The job of the path's first match, or an error reply (404 JOB_NOT_FOUND / JOB_EXPIRED).
  std::shared_ptr<Job> job_or_404(const std::string& id, httplib::Response& res);
  nlohmann::json info() const;

  ServerConfig config_;
  httplib::Server http_;
  Metrics metrics_;
  WebFiles web_;
  JobStore store_;
  MeshStore meshes_;
  Notifier notifier_;  // before queue_: the queue sends through it until it stops
  JobQueue queue_;
  std::unique_ptr<api::Generator> generator_;
  std::vector<std::string> restore_warnings_;
  std::atomic<bool> ready_{false}, draining_{false};
  std::atomic<int> streams_{0};
  std::string model_name_;
};

// Constant-time comparison of an offered key with a configured one.
bool keys_equal(const std::string& a, const std::string& b);

}  // namespace hoidini::server
