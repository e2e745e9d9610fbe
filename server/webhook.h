// Completion webhooks (docs/http-api.md#webhooks): a job submitted with {"notify": {"url": URL}} has
// its final job JSON POSTed to URL once it reaches a terminal state, signed so the receiver can
// trust it:
//   X-Hoidini-Signature: t=<unix seconds>,sha256=<hex HMAC-SHA256(secret, "<t>.<body>")>
//   X-Hoidini-Job: <job id>
// Off unless the server is started with an allow-list of hosts (--webhook-allow HOST[:PORT]) and a
// secret; a URL whose host is not listed is a field violation of notify.url at submission. Sent by
// one thread of its own (never a worker or an HTTP thread), each with a timeout and up to
// `attempts` tries with a growing pause; a delivery that fails is logged, the job is unaffected.
// The owner learns of each delivery's end (on_done): delivered, or given up after every attempt; a
// delivery cut short by the stop is neither, so the job queue keeps it pending and sends it again at
// the next start (docs/http-api.md#webhooks: at least once).
#pragma once

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace hoidini::server {

struct WebhookConfig {
  std::vector<std::string> allowed_hosts;  // "host" or "host:port", lower case; empty: webhooks off
  std::string secret;
  int attempts = 3;
  double timeout_s = 10;
  bool enabled() const { return !allowed_hosts.empty(); }
};

// "" when the URL may be notified, else why ("must be an http or https URL", "names a host ...").
std::string check_webhook_url(const std::string& url, const WebhookConfig& config);
// Lower-case hex HMAC-SHA256.
std::string hmac_sha256_hex(const std::string& key, const std::string& data);

class Notifier {
 public:
  explicit Notifier(WebhookConfig config);
  ~Notifier();  // delivers what is queued (each try bounded by the timeout), then stops
  // Queues a delivery; returns at once.
  void send(std::string url, std::string job_id, std::string body);
  // Called on the notifier's thread when a delivery ends, delivered or given up (not when the stop
  // cut it short); replaces the previous one, null for none. Returns after any call in progress.
  void on_done(std::function<void(const std::string& job_id)> done);

 private:
  struct Delivery {
    std::string url, job_id, body;
  };
  void loop();
  bool deliver(const Delivery& d) const;

  WebhookConfig config_;
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<Delivery> queue_;
  bool stopping_ = false;
  std::mutex done_mutex_;  // held while on_done_ runs
  std::function<void(const std::string&)> on_done_;
  std::thread thread_;
};

}  // namespace hoidini::server
