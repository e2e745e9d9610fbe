#include "service.h"

#include <omp.h>
#include <sys/socket.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <random>

#include "hash.h"
#include "log.h"
#include "nn/check.h"

namespace hoidini::server {

using nlohmann::json;
using detail::concat;

namespace {

// A client's X-Request-Id when it is short printable ASCII (it is echoed in a header), else a new one.
std::string request_id_of(const httplib::Request& req) {
  const std::string id = req.get_header_value("X-Request-Id");
  const bool ok = !id.empty() && id.size() <= 128 &&
                  std::all_of(id.begin(), id.end(), [](char c) { return c > 0x20 && c < 0x7f; });
  if (ok) return id;
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  return api::hex64(rng());
}

bool origin_allowed(const std::vector<std::string>& allowed, const std::string& origin) {
  return !origin.empty() && std::any_of(allowed.begin(), allowed.end(),
                                        [&](const std::string& a) { return a == "*" || a == origin; });
}

void cors_headers(const std::vector<std::string>& allowed, const httplib::Request& req, httplib::Response& res) {
  const std::string origin = req.get_header_value("Origin");
  if (!origin_allowed(allowed, origin)) return;
  res.set_header("Access-Control-Allow-Origin", origin);
  res.set_header("Vary", "Origin");
  res.set_header("Access-Control-Expose-Headers", "Location, Retry-After, ETag, X-Request-Id, Content-Disposition");
}

}  // namespace

bool keys_equal(const std::string& a, const std::string& b) {
  // Every byte of the longer one is visited, whatever differs where.
  const size_t n = std::max(a.size(), b.size());
  unsigned diff = a.size() == b.size() ? 0u : 1u;
  for (size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? a[i] : 0, y = i < b.size() ? b[i] : 0;
    diff |= unsigned(x ^ y);
  }
  return diff == 0;
}

Service::Service(ServerConfig config)
    : config_(std::move(config)),
      metrics_(HOIDINI_VERSION),
      web_(api::resolve_data_paths(config_.assets).web),
      store_(config_.data_dir),
      meshes_(store_.meshes_dir(), geometry::MeshLimits{}),
      notifier_(config_.webhooks),
      queue_(store_, meshes_, metrics_, config_.queue, &notifier_) {
  restore_warnings_ = queue_.restore();
  http_.new_task_queue = [n = config_.http_threads] { return new httplib::ThreadPool(size_t(n)); };
  metrics_.http_threads(config_.http_threads);
  http_.set_keep_alive_timeout(time_t(std::max(1.0, config_.keep_alive_s)));
  http_.set_keep_alive_max_count(100);
  http_.set_read_timeout(time_t(config_.read_timeout_s));
  http_.set_write_timeout(time_t(config_.write_timeout_s));
  http_.set_payload_max_length(size_t(config_.max_body_bytes));
  // Headers and body go out as separate writes: with Nagle's algorithm each kept-alive answer then
  // waits for the client's delayed ACK (40 ms on Linux; measured, scripts/bench-server).
  http_.set_tcp_nodelay(true);
  // SO_REUSEADDR only: httplib's default adds SO_REUSEPORT, with which a second server on a busy
  // port binds too and the kernel splits the connections between the two.
  http_.set_socket_options([](socket_t sock) {
    int yes = 1;
    setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  });
  install_middleware();
  install_system_routes();
  install_job_routes();
  install_stream_routes();
  install_file_routes();
  install_web_routes();
  metrics_.ready(false);
}

Service::~Service() {
  stop();
  queue_.shutdown(0);  // the workers use generator_, which is destroyed before queue_
}

int Service::bind() {
  const int port = config_.port == 0 ? http_.bind_to_any_port(config_.host)
                                     : (http_.bind_to_port(config_.host, config_.port) ? config_.port : -1);
  HOI_CHECK(port > 0, "cannot listen on ", config_.host, ":", config_.port,
            " (in use, or not an address of this machine)");
  return port;
}

void Service::serve() { http_.listen_after_bind(); }

void Service::load() {
  const api::DataPaths paths = api::resolve_data_paths(config_.assets);
  generator_ = api::Generator::load(paths, config_.queue.request_limits);
  const api::GenerationModel& m = generator_->model();
  model_name_ = std::filesystem::path(m.path).filename().string() + "@" + api::hex64(m.fnv1a64);
  metrics_.model_loaded(model_name_);
  queue_.start(*generator_);
  queue_.expire();
  ready_ = true;
  metrics_.ready(true);
}

void Service::drain() {
  if (draining_.exchange(true)) return;
  metrics_.ready(false);
  log_event("info", {{"event", "draining"}, {"graceSeconds", config_.shutdown_grace_s}});
  queue_.shutdown(config_.shutdown_grace_s);
}

void Service::stop() {
  draining_ = true;
  if (http_.is_running()) http_.stop();
}

bool Service::authorized(const httplib::Request& req) const {
  if (config_.api_keys.empty()) return true;
  std::string offered = req.get_header_value("X-Api-Key");
  const std::string auth = req.get_header_value("Authorization");
  if (offered.empty() && auth.rfind("Bearer ", 0) == 0) offered = auth.substr(7);
  bool ok = false;
  for (const std::string& k : config_.api_keys) ok |= keys_equal(offered, k);  // no early exit
  return ok && !offered.empty();
}

httplib::Server::Handler Service::handle(const std::string& route, Handler h, bool is_public, bool stream) {
  return [this, route, h = std::move(h), is_public, stream](const httplib::Request& req, httplib::Response& res) {
    // An HTTP thread's OpenMP regions (a submission's checks, a mesh upload) run on that thread
    // alone: a team of two leaves an idle libgomp pool behind, and once libgomp manages more
    // threads than there are cores its barriers stop spinning: the jobs' threads then slept at
    // every barrier (decisions.md "OpenMP and the HTTP threads").
    static thread_local const bool serial = (omp_set_num_threads(1), true);
    (void)serial;
    const auto t0 = std::chrono::steady_clock::now();
    metrics_.handler_started();
    struct Ended {
      Metrics& m;
      ~Ended() { m.handler_ended(); }
    } ended{metrics_};
    const std::string rid = res.get_header_value("X-Request-Id");  // set before routing
    if (!is_public && !authorized(req)) {
      res.set_header("WWW-Authenticate", "Bearer");
      reply_error(res, {401, "API_KEY_INVALID", "A valid API key is required (Authorization: Bearer KEY or X-Api-Key)"});
    } else {
      try {
        h(req, res);
      } catch (const std::exception& e) {
        log_event("error", {{"event", "handler_exception"}, {"route", route}, {"requestId", rid}, {"error", e.what()}});
        reply_error(res, {500, "INTERNAL", "Internal error; see the server's log for request " + rid});
      }
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // A 2xx left unset is httplib's to choose (206 for a Range request): count it as it will go out.
    const int status = res.status == -1 ? (req.ranges.empty() ? 200 : 206) : res.status;
    metrics_.request(route, req.method, status, stream ? -1.0 : s);
    log_event(route == "/healthz" || route == "/readyz" || route == "/metrics" ? "debug" : "info",
              {{"event", "request"}, {"requestId", rid}, {"method", req.method}, {"route", route},
               {"status", status}, {"ms", 1000 * s}});
  };
}

void Service::install_middleware() {
  // Before the body is read: 0.11.4 caps only bodies that announce their length.
  http_.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    const auto refused = [&](ErrorReply e) {  // answered before routing: counted and logged here
      reply_error(res, e);
      metrics_.request("pre-routing", req.method, e.status, -1);
      log_event("info", {{"event", "request"}, {"requestId", res.get_header_value("X-Request-Id")},
                         {"method", req.method}, {"route", "pre-routing"}, {"status", e.status}, {"reason", e.reason}});
      return httplib::Server::HandlerResponse::Handled;
    };
    res.set_header("X-Request-Id", request_id_of(req));  // handle() replaces it with the same rule's answer
    cors_headers(config_.cors_origins, req, res);
    if (req.method == "OPTIONS") {  // a CORS preflight
      if (origin_allowed(config_.cors_origins, req.get_header_value("Origin"))) {
        res.set_header("Access-Control-Allow-Methods", "GET, POST, DELETE, OPTIONS");
        res.set_header("Access-Control-Allow-Headers",
                       "Authorization, Content-Type, X-Api-Key, Last-Event-ID, Idempotency-Key, X-Request-Id");
        res.set_header("Access-Control-Max-Age", "600");
      }
      res.status = 204;
      return httplib::Server::HandlerResponse::Handled;
    }
    // Any method: 0.11.4 reads a chunked body whole (unbounded) before routing, whatever the method.
    if (req.has_header("Transfer-Encoding")) {
      return refused({411, "LENGTH_REQUIRED", "Chunked request bodies are not accepted; send Content-Length"});
    }
    const bool body = req.method == "POST" || req.method == "PUT" || req.method == "PATCH";
    if (!req.has_header("Content-Length")) {
      if (!body) return httplib::Server::HandlerResponse::Unhandled;
      return refused({411, "LENGTH_REQUIRED", "A request body needs a Content-Length header"});
    }
    const std::string len = req.get_header_value("Content-Length");
    const bool digits = !len.empty() && len.size() < 19 && std::all_of(len.begin(), len.end(), ::isdigit);
    if (!digits) {
      return refused({400, "BAD_REQUEST", "Content-Length must be a decimal number"});
    }
    const int64_t n = std::stoll(len);
    if (n > config_.max_body_bytes) {
      if (req.method == "POST" && req.path == "/v1/jobs") metrics_.job_rejected("PAYLOAD_TOO_LARGE");
      return refused({413, "PAYLOAD_TOO_LARGE",
                      concat("The request body is larger than the limit of ", config_.max_body_bytes, " bytes")});
    }
    // httplib parses a form-encoded body as parameters and refuses one above 8 KiB with a bare 413;
    // the API never reads forms (curl -d sends that type by default), so say what to send instead.
    const std::string type = req.get_header_value("Content-Type");
    if (n > 8192 && type.rfind("application/x-www-form-urlencoded", 0) == 0) {
      return refused({415, "UNSUPPORTED_MEDIA_TYPE",
                      "Send a large body as application/json (a job) or as the mesh's own type (a mesh), not "
                      "application/x-www-form-urlencoded (curl -d's default; use -H 'Content-Type: ...')"});
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  // httplib's own errors (no route, 413, a bad request line) get the envelope; ours keep their body.
  http_.set_error_handler([this](const httplib::Request& req, httplib::Response& res) {
    // 0.11.4 calls this for every answer >= 400, ours too, and then applies the request's Range to it
    // (a 404 cut to 2 bytes with a Content-Range). The request is httplib's own non-const object,
    // handed over as const: clearing its ranges here keeps every error answer whole (decisions.md).
    const_cast<httplib::Request&>(req).ranges.clear();
    if (!res.body.empty()) return;
    if (!res.has_header("X-Request-Id")) res.set_header("X-Request-Id", request_id_of(req));
    const int s = res.status;
    const std::string reason = s == 404 ? "NOT_FOUND" : s == 413 ? "PAYLOAD_TOO_LARGE" : s == 405 ? "METHOD_NOT_ALLOWED"
                                                                                                   : "BAD_REQUEST";
    const std::string message = s == 404 ? "No such resource: " + req.method + " " + req.path
                                         : concat("The request was refused (HTTP ", s, ")");
    reply_error(res, {s, reason, message});
    metrics_.request("unmatched", req.method, s, -1);
  });
  http_.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr) {
    reply_error(res, {500, "INTERNAL", "Internal error"});
  });
}

std::shared_ptr<Job> Service::job_or_404(const std::string& id, httplib::Response& res) {
  std::shared_ptr<Job> job = valid_id(id) ? queue_.find(id) : nullptr;
  if (!job) {
    reply_error(res, {404, "JOB_NOT_FOUND", "No job '" + id.substr(0, 64) + "'"});
    return nullptr;
  }
  std::unique_lock lock(job->mutex);
  const bool past = terminal(job->state) && job->expire_time && *job->expire_time <= Clock::now();
  if (past && !job->expired) {  // retention runs after each job; a quiet server applies it on the next read
    lock.unlock();
    queue_.expire();
    lock.lock();
  }
  if (job->expired) {
    reply_error(res, {404, "JOB_EXPIRED", "Job '" + id + "' ended and its results were removed by the retention policy"});
    return nullptr;
  }
  return job;
}

}  // namespace hoidini::server
