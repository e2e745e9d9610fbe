// hoidini-server: the HTTP job service (docs/http-api.md). Binds first (so /healthz answers while
// the model loads), prints "listening on http://HOST:PORT", loads the model and starts the
// workers; SIGTERM or SIGINT drains (docs/http-api.md#shutdown) and exits 0, a second one exits
// at once (130). Exit 1 when it cannot start (a port in use, an unreadable model, a data folder of
// a newer format), 2 for bad flags; either with one line on stderr.
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <thread>

#include "args.h"
#include "commands.h"
#include "log.h"
#include "service.h"

using namespace hoidini;
using detail::concat;

namespace {

int cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  return sched_getaffinity(0, sizeof set, &set) == 0 ? CPU_COUNT(&set) : int(std::thread::hardware_concurrency());
}

std::vector<std::string> read_keys(const std::string& path) {
  std::ifstream in(path);
  HOI_CHECK(in, path, ": cannot read the API key file");
  std::vector<std::string> keys;
  for (std::string line; std::getline(in, line);) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
    if (!line.empty() && line[0] != '#') keys.push_back(line);
  }
  HOI_CHECK(!keys.empty(), path, ": no API key in the file (one per line)");
  return keys;
}

struct Flags {
  server::ServerConfig config;
  int threads = 0;
  std::string key_file, log_level = "info";
  bool allow_oversubscribe = false;
};

cli::Args declare(Flags& f) {
  server::ServerConfig& c = f.config;
  server::QueueConfig& q = c.queue;
  cli::Args a("usage: hoidini-server [--host H] [--port P] [--data-dir DIR] [--workers N] [--threads-per-job T] [options]");
  a.option("--host", c.host, "H", "address to listen on (default 127.0.0.1; 0.0.0.0 for every interface)")
      .option("--port", c.port, "P", "port (default 8080; 0 takes a free one, printed at start)")
      .option("--data-dir", c.data_dir, "DIR", "jobs, results and uploaded meshes (default ./hoidini-data)")
      .option("--assets-dir", c.assets.data_dir, "DIR", "the model, body and object library (default: the installed share/hoidini)")
      .option("--model", c.assets.model, "FILE", "the model file (default: the embedded model)")
      .option("--web-root", c.assets.web, "DIR", "the web page served at / (default: the installed share/hoidini/web)")
      .option("--workers", q.workers, "N", "jobs run at once (default 1)")
      .option("--threads-per-job", f.threads, "T", "OpenMP threads of each job (default: the cores over the workers)")
      .option("--queue-capacity", q.capacity, "Q", "queued jobs before submissions get 429 (default 16)")
      .option("--worker-nice", q.worker_nice, "N",
              "the workers' nice value, 0-19: HTTP threads get a busy core first (default 10)")
      .option("--job-timeout", q.job_timeout_s, "S", "seconds a job may run before it fails DEADLINE_EXCEEDED (default 3600)")
      .option("--retention", q.retention_s, "S", "seconds a finished job's results are kept (default 86400)")
      .option("--retention-jobs", q.retention_jobs, "N", "finished jobs whose results are kept (default 256)")
      .option("--retention-bytes", q.retention_bytes, "B", "bytes of results kept (default 2 GiB)")
      .option("--tombstone-retention", q.tombstone_s, "S",
              "seconds an expired job still answers JOB_EXPIRED after it ended, then it is forgotten (default 604800)")
      .option("--mesh-retention", q.mesh_retention_s, "S",
              "seconds an uploaded mesh is kept after a job last used it or it was last uploaded (default 604800)")
      .option("--max-frames", q.request_limits.max_frames, "N", "frames a job may ask for (default 4000)")
      .option("--max-samples", q.request_limits.max_samples, "N", "samples a job may ask for (default 16)")
      .option("--max-dno-steps", q.request_limits.max_dno_steps, "N", "DNO steps per phase a job may ask for (default 5000)")
      .option("--max-prompt-bytes", q.request_limits.max_prompt_bytes, "N", "prompt length in bytes (default 1000)")
      .option("--max-mesh-bytes", q.request_limits.max_mesh_bytes, "N", "an uploaded or inline mesh's bytes (default 64 MiB)")
      .option("--max-body-bytes", c.max_body_bytes, "N", "a request body's bytes (default 96 MiB)")
      .option("--max-streams", c.max_streams, "N", "event streams and waits open at once (default 16)")
      .option("--http-threads", c.http_threads, "N", "HTTP threads (default 32; above --max-streams)")
      .option("--heartbeat", c.heartbeat_s, "S", "seconds between SSE keep-alive comments (default 15)")
      .option("--shutdown-grace", c.shutdown_grace_s, "S", "seconds running jobs get to finish on SIGTERM (default 25)")
      .custom("--api-key", [&](const std::string& v) -> std::string {
        if (v.empty()) return "must not be empty";
        c.api_keys.push_back(v);
        return "";
      }, "KEY", "require this key (Authorization: Bearer KEY or X-Api-Key); may be repeated; also $HOIDINI_API_KEY")
      .option("--api-key-file", f.key_file, "FILE", "require one of the keys in FILE (one per line)")
      .flag("--metrics-public", c.metrics_public, "serve /metrics without a key")
      .custom("--cors-origin", [&](const std::string& v) -> std::string {
        c.cors_origins.push_back(v);
        return "";
      }, "ORIGIN", "let pages of ORIGIN (e.g. http://localhost:3000, or *) call the API; may be repeated")
      .custom("--webhook-allow", [&](const std::string& v) -> std::string {
        std::string host;
        for (char ch : v) host += char(std::tolower(static_cast<unsigned char>(ch)));
        c.webhooks.allowed_hosts.push_back(host);
        return "";
      }, "HOST[:PORT]", "allow completion webhooks (notify.url) to this host; may be repeated")
      .option("--webhook-secret", c.webhooks.secret, "S", "the webhooks' HMAC-SHA256 key (also $HOIDINI_WEBHOOK_SECRET)")
      .option("--log-level", f.log_level, "L", "debug, info, warning or error (default info)")
      .flag("--allow-oversubscribe", f.allow_oversubscribe, "allow workers x threads above the cores (slow: for tests of concurrency)");
  return a;
}

// The flags' combinations; "" or why they are refused.
std::string check(Flags& f) {
  server::QueueConfig& q = f.config.queue;
  const int n = cores();
  if (q.workers < 1 || q.workers > 64) return "--workers must be in [1, 64]";
  if (f.threads == 0) f.threads = std::max(1, n / q.workers);
  if (f.threads < 1 || f.threads > 256) return "--threads-per-job must be in [1, 256]";
  if (q.workers * f.threads > n && !f.allow_oversubscribe)
    return concat("--workers ", q.workers, " x --threads-per-job ", f.threads, " = ", q.workers * f.threads,
                  " threads exceed this machine's ", n, " cores (oversubscribed OpenMP is many times slower)");
  q.threads_per_job = f.threads;
  if (q.capacity < 0) return "--queue-capacity must be >= 0";
  if (q.worker_nice < 0 || q.worker_nice > 19) return "--worker-nice must be in [0, 19]";
  if (f.config.max_streams < 1 || f.config.http_threads < f.config.max_streams + 4)
    return "--http-threads must exceed --max-streams by at least 4 (health, metrics and submissions need threads)";
  if (f.config.port < 0 || f.config.port > 65535) return "--port must be in [0, 65535]";
  if (!server::valid_log_level(f.log_level)) return "--log-level must be debug, info, warning or error";
  if (!(q.job_timeout_s > 0) || !(f.config.heartbeat_s > 0)) return "--job-timeout, --heartbeat must be > 0";
  if (!(q.mesh_retention_s > 0)) return "--mesh-retention must be > 0 (an upload must outlive its response)";
  if (!(q.retention_s >= 0) || !(q.tombstone_s >= 0) || !(f.config.shutdown_grace_s >= 0))
    return "--retention, --tombstone-retention, --shutdown-grace must be >= 0";
  if (!f.key_file.empty())
    for (const std::string& k : read_keys(f.key_file)) f.config.api_keys.push_back(k);
  if (const char* k = std::getenv("HOIDINI_API_KEY"); k && *k) f.config.api_keys.push_back(k);
  if (const char* s = std::getenv("HOIDINI_WEBHOOK_SECRET"); s && *s && f.config.webhooks.secret.empty())
    f.config.webhooks.secret = s;
  if (f.config.webhooks.enabled() && f.config.webhooks.secret.empty())
    return "--webhook-allow needs --webhook-secret (or $HOIDINI_WEBHOOK_SECRET) to sign the webhooks";
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  Flags f;
  cli::Args args = declare(f);
  try {
    if (!args.parse(std::vector<std::string>(argv + 1, argv + argc))) {
      std::cout << args.usage();
      return 0;
    }
    if (const std::string why = check(f); !why.empty()) throw cli::UsageError(why);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hoidini-server: %s\n", cli::one_line(e.what()).c_str());
    return 2;
  }
  server::set_log_level(f.log_level);

  // Every thread made from here on blocks the two signals; this one waits for them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  std::unique_ptr<server::Service> service;
  int port = 0;
  try {
    service = std::make_unique<server::Service>(f.config);
    port = service->bind();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hoidini-server: %s\n", cli::one_line(e.what()).c_str());
    return 1;
  }
  for (const std::string& w : service->restore_warnings()) server::log_event("warning", {{"event", "restore"}, {"warning", w}});
  std::thread http([&] { service->serve(); });
  std::printf("listening on http://%s:%d\n", f.config.host.c_str(), port);
  std::fflush(stdout);
  server::log_event("info", {{"event", "listening"}, {"host", f.config.host}, {"port", port},
                             {"workers", f.config.queue.workers}, {"threadsPerJob", f.config.queue.threads_per_job}});

  std::atomic<int> exit_code{0};
  std::thread loader([&] {
    try {
      service->load();
      server::log_event("info", {{"event", "ready"}});
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hoidini-server: %s\n", cli::one_line(e.what()).c_str());
      exit_code = 1;
      kill(getpid(), SIGTERM);
    }
  });
  int sig = 0;
  sigwait(&signals, &sig);
  // A second signal ends it at once.
  std::thread([signals]() mutable {
    int again = 0;
    sigwait(&signals, &again);
    std::_Exit(130);
  }).detach();
  server::log_event("info", {{"event", "signal"}, {"signal", sig == SIGTERM ? "SIGTERM" : "SIGINT"}});
  loader.join();
  service->drain();
  service->stop();
  http.join();
  server::log_event("info", {{"event", "stopped"}});
  return exit_code.load();
}
