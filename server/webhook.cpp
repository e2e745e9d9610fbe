#include "webhook.h"

#include <httplib.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <algorithm>
#include <chrono>
#include <optional>
#include <regex>

#include "log.h"

namespace hoidini::server {

namespace {

struct Url {
  std::string scheme, host, port, path;
};

std::optional<Url> parse_url(const std::string& url) {
  static const std::regex re(R"(^(https?)://([A-Za-z0-9.-]{1,253})(?::([0-9]{1,5}))?(/[!-~]*)?$)");
  std::smatch m;
  if (url.size() > 2000 || !std::regex_match(url, m, re)) return std::nullopt;
  Url u{m[1], m[2], m[3], m[4].matched ? m[4].str() : "/"};
  std::transform(u.host.begin(), u.host.end(), u.host.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return u;
}

}  // namespace

std::string check_webhook_url(const std::string& url, const WebhookConfig& config) {
  if (!config.enabled()) return "cannot be used: webhooks are off on this server (it was started without --webhook-allow)";
  const std::optional<Url> u = parse_url(url);
  if (!u) return "must be an http or https URL (scheme://host[:port]/path)";
  const std::string host_port = u->host + (u->port.empty() ? "" : ":" + u->port);
  const bool listed = std::any_of(config.allowed_hosts.begin(), config.allowed_hosts.end(),
                                  [&](const std::string& a) { return a == u->host || a == host_port; });
  if (!listed) return "names a host that is not on the server's webhook allow-list ('" + host_port + "')";
  return "";
}

std::string hmac_sha256_hex(const std::string& key, const std::string& data) {
  unsigned char mac[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  HMAC(EVP_sha256(), key.data(), int(key.size()), reinterpret_cast<const unsigned char*>(data.data()), data.size(),
       mac, &len);
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned i = 0; i < len; ++i) out += hex[mac[i] >> 4], out += hex[mac[i] & 15];
  return out;
}

Notifier::Notifier(WebhookConfig config) : config_(std::move(config)) {
  if (config_.enabled()) thread_ = std::thread([this] { loop(); });
}

Notifier::~Notifier() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  ready_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void Notifier::send(std::string url, std::string job_id, std::string body) {
  if (!config_.enabled()) return;
  {
    std::lock_guard lock(mutex_);
    queue_.push_back({std::move(url), std::move(job_id), std::move(body)});
  }
  ready_.notify_one();
}

void Notifier::loop() {
  for (;;) {
    Delivery d;
    {
      std::unique_lock lock(mutex_);
      ready_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, nothing left
      d = std::move(queue_.front());
      queue_.pop_front();
    }
    bool ok = false;
    for (int attempt = 1; attempt <= config_.attempts && !ok; ++attempt) {
      ok = deliver(d);
      if (!ok && attempt < config_.attempts) {
        std::unique_lock lock(mutex_);  // a pause that a stop cuts short
        ready_.wait_for(lock, std::chrono::seconds(attempt * attempt), [&] { return stopping_; });
      }
    }
    bool stopped;
    {
      std::lock_guard lock(mutex_);
      stopped = stopping_;
    }
    if (!ok && stopped) {  // cut short: still pending, sent again at the next start
      log_event("warning", {{"event", "webhook_deferred"}, {"job", d.job_id}});
      continue;
    }
    log_event(ok ? "info" : "warning", {{"event", ok ? "webhook_delivered" : "webhook_failed"}, {"job", d.job_id}});
    std::lock_guard done(done_mutex_);
    if (on_done_) on_done_(d.job_id);
  }
}

void Notifier::on_done(std::function<void(const std::string& job_id)> done) {
  std::lock_guard lock(done_mutex_);
  on_done_ = std::move(done);
}

bool Notifier::deliver(const Delivery& d) const {
  const std::optional<Url> u = parse_url(d.url);
  if (!u) return false;
  httplib::Client client(u->scheme + "://" + u->host + (u->port.empty() ? "" : ":" + u->port));
  const time_t t = std::max<time_t>(1, time_t(config_.timeout_s));
  client.set_connection_timeout(t, 0);
  client.set_read_timeout(t, 0);
  client.set_write_timeout(t, 0);
  const std::string ts = std::to_string(
      std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count());
  const httplib::Headers headers = {
      {"X-Hoidini-Signature", "t=" + ts + ",sha256=" + hmac_sha256_hex(config_.secret, ts + "." + d.body)},
      {"X-Hoidini-Job", d.job_id}};
  const httplib::Result r = client.Post(u->path, headers, d.body, "application/json");
  return r && r->status >= 200 && r->status < 300;
}

}  // namespace hoidini::server
