// The jobs collection (docs/http-api.md#jobs): POST /v1/jobs, GET /v1/jobs, GET /v1/jobs/{id},
// POST /v1/jobs/{id}:cancel, DELETE /v1/jobs/{id}, GET /v1/jobs/{id}:wait.
#include <random>

#include "hash.h"
#include "log.h"
#include "service.h"

namespace hoidini::server {

using nlohmann::json;
using detail::concat;

namespace {

constexpr const char* kJobId = R"(([a-z0-9][a-z0-9-]{1,63}))";

ErrorReply refusal_reply(const QueueRefusal& r) { return {r.status, r.reason, r.message, {}, r.retry_after_s}; }

// "30s", "1.5s" or "30" -> seconds; nullopt for anything else.
std::optional<double> parse_duration(const std::string& s) {
  std::string t = s;
  if (!t.empty() && t.back() == 's') t.pop_back();
  if (t.empty() || t.size() > 12) return std::nullopt;
  size_t used = 0;
  double v;
  try {
    v = std::stod(t, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used != t.size() || !(v >= 0)) return std::nullopt;
  return v;
}

// The deepest nesting of arrays and objects in JSON text (strings skipped), to refuse a body whose
// depth would make the recursive parts of the JSON code (dump, the readers) recurse without bound.
int json_depth(const std::string& text) {
  int depth = 0, deepest = 0;
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}
constexpr int kMaxJsonDepth = 32;  // a generation request nests 4 deep

// The filter parameter as sent: httplib 0.11.4 splits "filter=state=RUNNING" at its last '=',
// so an unencoded value is read from the raw target.
std::string filter_param(const httplib::Request& req) {
  const std::string& t = req.target;
  const size_t q = t.find('?');
  for (size_t i = q; i != std::string::npos && i < t.size(); i = t.find('&', i + 1)) {
    if (t.compare(i + 1, 7, "filter=") != 0) continue;
    const size_t end = t.find('&', i + 1);
    const std::string raw = t.substr(i + 8, end == std::string::npos ? std::string::npos : end - i - 8);
    return raw.find('%') == std::string::npos ? raw : req.get_param_value("filter");
  }
  return req.get_param_value("filter");
}

// The body's requestId (or the Idempotency-Key header) and the body without it.
std::optional<std::string> take_request_id(const httplib::Request& req, json& body, std::vector<api::FieldViolation>& v) {
  std::string id = req.get_header_value("Idempotency-Key");
  if (body.contains("requestId")) {
    if (!body["requestId"].is_string() && !body["requestId"].is_null()) {
      v.push_back({"requestId", "must be a string"});
      return std::nullopt;
    }
    if (body["requestId"].is_string()) id = body["requestId"].get<std::string>();
    body.erase("requestId");
  }
  const bool printable = std::all_of(id.begin(), id.end(), [](char c) { return c > 0x20 && c < 0x7f; });
  if (id.size() > 128 || !printable) {
    v.push_back({"requestId", "must be at most 128 printable ASCII characters"});
    return std::nullopt;
  }
  return id;
}

// The body's {"notify": {"url"}} (webhook.h), removed from it; "" when absent or refused.
std::string take_notify(json& body, const WebhookConfig& webhooks, std::vector<api::FieldViolation>& v) {
  if (!body.contains("notify")) return "";
  const json n = body["notify"];
  body.erase("notify");
  if (n.is_null()) return "";
  if (!n.is_object() || n.size() != 1 || !n.contains("url") || !n["url"].is_string()) {
    v.push_back({"notify", "must be {\"url\": URL}"});
    return "";
  }
  const std::string url = n["url"].get<std::string>();
  if (const std::string why = check_webhook_url(url, webhooks); !why.empty()) {
    v.push_back({"notify.url", why});
    return "";
  }
  return url;
}

}  // namespace

// POST /v1/jobs: parse, check (Generator::check), draw the seed, queue; the job at once.
void Service::create_job(const httplib::Request& req, httplib::Response& res) {
  const auto refuse = [&](ErrorReply e) {
    metrics_.job_rejected(e.reason);
    reply_error(res, e);
  };
  if (draining_) return refuse({503, "SHUTTING_DOWN", "The server is shutting down", {}, 5});
  if (!ready_) return refuse({503, "NOT_READY", "The model is still loading; retry shortly", {}, 5});
  if (json_depth(req.body) > kMaxJsonDepth)
    return refuse({400, "INVALID_JSON", concat("The body nests deeper than ", kMaxJsonDepth, " levels")});
  json body = json::parse(req.body, nullptr, false);
  if (body.is_discarded() || !body.is_object())
    return refuse({400, "INVALID_JSON", "The body must be a JSON object (a generation request)"});
  std::vector<api::FieldViolation> violations;
  const std::optional<std::string> request_id = take_request_id(req, body, violations);
  const std::string hash = api::hex64(api::fnv1a64(body.dump(-1, ' ', false, json::error_handler_t::replace)));
  const std::string notify_url = take_notify(body, config_.webhooks, violations);
  api::GenerationRequest request = api::request_from_json(
      body, violations, [this](const std::string& id) { return meshes_.get(id); }, config_.queue.request_limits);
  if (violations.empty()) violations = generator_->check(request);
  if (!violations.empty()) return refuse({400, "INVALID_ARGUMENT", "The request has invalid fields", violations});
  if (!request.seed) {  // drawn now, so that a rerun after a restart gives the same bytes
    static thread_local std::mt19937_64 rng{std::random_device{}()};
    request.seed = rng();
    body["seed"] = std::to_string(*request.seed);
  }
  QueueRefusal refusal;
  bool created = false;
  const std::shared_ptr<Job> job =
      queue_.submit({*request_id, notify_url, std::move(body), hash, request.to_json()}, refusal, created);
  if (!job) return reply_error(res, refusal_reply(refusal));
  res.set_header("Location", "/v1/jobs/" + job->id);
  reply_json(res, 200, job->to_json());
}

// GET /v1/jobs?pageSize=&pageToken=&filter=state=S: newest first.
void Service::list_jobs(const httplib::Request& req, httplib::Response& res) {
  std::vector<api::FieldViolation> v;
  int64_t size = 50;
  if (req.has_param("pageSize")) {
    const std::string s = req.get_param_value("pageSize");
    const bool digits = !s.empty() && s.size() < 7 && std::all_of(s.begin(), s.end(), ::isdigit);
    if (!digits || std::stoll(s) > 1000) v.push_back({"pageSize", "must be an integer in [0, 1000]"});
    else size = std::stoll(s) == 0 ? 50 : std::stoll(s);
  }
  std::optional<JobState> state;
  if (req.has_param("filter")) {  // "state=RUNNING" (or its URL-encoded form)
    const std::string f = filter_param(req);
    if (f.rfind("state=", 0) == 0) state = parse_state(f.substr(6));
    if (!state) v.push_back({"filter", "must be state=QUEUED|RUNNING|CANCELLING|SUCCEEDED|FAILED|CANCELLED"});
  }
  const std::string after = req.get_param_value("pageToken");
  if (!after.empty() && (!valid_id(after) || !queue_.find(after))) v.push_back({"pageToken", "is not a token of this server"});
  if (!v.empty()) return reply_error(res, {400, "INVALID_ARGUMENT", "Bad list parameters", v});
  bool more = false;
  json jobs = json::array();
  const std::vector<std::shared_ptr<Job>> page = queue_.list(state, after, size, more);
  for (const std::shared_ptr<Job>& j : page) jobs.push_back(j->to_json());
  reply_json(res, 200, {{"jobs", jobs}, {"nextPageToken", more ? json(page.back()->id) : json("")}});
}

// GET /v1/jobs/{id}:wait?timeout=30s: the job once it is done, or at the timeout (a long poll).
void Service::wait_job(const httplib::Request& req, httplib::Response& res) {
  const std::shared_ptr<Job> job = job_or_404(req.matches[1], res);
  if (!job) return;
  double timeout = 30;
  if (req.has_param("timeout")) {
    const auto t = parse_duration(req.get_param_value("timeout"));
    if (!t) return reply_error(res, {400, "INVALID_ARGUMENT", "Bad timeout", {{"timeout", "must be a duration such as 30s"}}});
    timeout = std::min(*t, config_.wait_cap_s);
  }
  if (streams_.fetch_add(1) >= config_.max_streams) {
    streams_.fetch_sub(1);
    return reply_error(res, {429, "TOO_MANY_STREAMS", "Too many open streams and waits", {}, 5});
  }
  metrics_.streams(streams_.load());
  {
    std::unique_lock lock(job->mutex);
    const auto until = std::chrono::steady_clock::now() +
                       std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(timeout));
    while (!terminal(job->state) && !draining_ && std::chrono::steady_clock::now() < until)
      job->changed.wait_until(lock, std::min(until, std::chrono::steady_clock::now() + std::chrono::seconds(1)));
  }
  metrics_.streams(streams_.fetch_sub(1) - 1);
  reply_json(res, 200, job->to_json());
}

void Service::install_job_routes() {
  http_.Post("/v1/jobs", handle("/v1/jobs", [this](const httplib::Request& req, httplib::Response& res) { create_job(req, res); }));

  http_.Get("/v1/jobs", handle("/v1/jobs", [this](const httplib::Request& req, httplib::Response& res) { list_jobs(req, res); }));

  http_.Get(std::string("/v1/jobs/") + kJobId, handle("/v1/jobs/{id}", [this](const httplib::Request& req, httplib::Response& res) {
    if (const auto job = job_or_404(req.matches[1], res)) reply_json(res, 200, job->to_json());
  }));

  http_.Post(std::string("/v1/jobs/") + kJobId + ":cancel",
             handle("/v1/jobs/{id}:cancel", [this](const httplib::Request& req, httplib::Response& res) {
    if (!job_or_404(req.matches[1], res)) return;
    QueueRefusal refusal;
    const std::shared_ptr<Job> job = queue_.cancel(req.matches[1], refusal);
    if (!job) return reply_error(res, refusal_reply(refusal));
    reply_json(res, 200, job->to_json());
  }));

  http_.Delete(std::string("/v1/jobs/") + kJobId, handle("/v1/jobs/{id}", [this](const httplib::Request& req, httplib::Response& res) {
    QueueRefusal refusal;  // JOB_NOT_FOUND, JOB_NOT_TERMINAL
    if (!queue_.remove(req.matches[1], refusal)) return reply_error(res, refusal_reply(refusal));
    reply_json(res, 200, json::object());
  }));

  http_.Get(std::string("/v1/jobs/") + kJobId + ":wait",
            handle("/v1/jobs/{id}:wait", [this](const httplib::Request& req, httplib::Response& res) { wait_job(req, res); }));
}

}  // namespace hoidini::server
