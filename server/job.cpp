#include "job.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>

namespace hoidini::server {

using nlohmann::json;

namespace {

const char* const kStateNames[kJobStates] = {"QUEUED", "RUNNING", "CANCELLING", "SUCCEEDED", "FAILED", "CANCELLED"};

json optional_time(const std::optional<Clock::time_point>& t) { return t ? json(rfc3339(*t)) : json(nullptr); }

}  // namespace

const char* state_name(JobState s) { return kStateNames[static_cast<int>(s)]; }

std::optional<JobState> parse_state(const std::string& name) {
  for (int i = 0; i < kJobStates; ++i)
    if (name == kStateNames[i]) return static_cast<JobState>(i);
  return std::nullopt;
}

bool terminal(JobState s) { return s == JobState::Succeeded || s == JobState::Failed || s == JobState::Cancelled; }

const char* rpc_status_name(RpcCode c) {
  switch (c) {
    case RpcCode::Cancelled: return "CANCELLED";
    case RpcCode::InvalidArgument: return "INVALID_ARGUMENT";
    case RpcCode::DeadlineExceeded: return "DEADLINE_EXCEEDED";
    case RpcCode::ResourceExhausted: return "RESOURCE_EXHAUSTED";
    case RpcCode::Internal: return "INTERNAL";
    case RpcCode::Unavailable: return "UNAVAILABLE";
  }
  return "UNKNOWN";
}

std::string rfc3339(Clock::time_point t) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(t.time_since_epoch()).count();
  const std::time_t s = static_cast<std::time_t>(ms / 1000);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[80];  // the longest int fields would need 78
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms % 1000));
  return buf;
}

std::optional<Clock::time_point> parse_rfc3339(const std::string& s) {
  std::tm tm{};
  int ms = 0, used = 0;
  if (std::sscanf(s.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d.%3dZ%n", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour,
                  &tm.tm_min, &tm.tm_sec, &ms, &used) != 7 || used != static_cast<int>(s.size()))
    return std::nullopt;
  tm.tm_year -= 1900, tm.tm_mon -= 1;
  const std::time_t t = timegm(&tm);
  if (t == -1) return std::nullopt;
  return Clock::time_point(std::chrono::seconds(t)) + std::chrono::milliseconds(ms);
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

namespace {
// The share of the job's work done (its steps weighted by their cost, dno::step_cost).
double fraction_of(const JobProgressView& v) {
  return v.work_total > 0 ? v.work / v.work_total : 0.0;
}
// A queued job's seconds to its estimated start (null otherwise).
json start_estimate_json(const Job& j) {
  if (j.state != JobState::Queued) return nullptr;
  return std::max(0.0, -seconds_since(j.start_estimate));
}
}  // namespace

std::optional<double> Job::eta_s_locked() const {
  if (!progress || progress->work <= progress->first_work) return std::nullopt;
  const JobProgressView& v = *progress;
  return seconds_since(v.first_at) * (v.work_total - v.work) / (v.work - v.first_work);
}

json Job::progress_json_locked() const {
  json p = {{"name", "jobs/" + id}, {"state", state_name(state)}};
  if (state == JobState::Queued)
    p["queuePosition"] = queue_position, p["startEstimateSeconds"] = start_estimate_json(*this);
  if (!progress) return p;
  const JobProgressView& v = *progress;
  const double fraction = fraction_of(v);
  const double elapsed = seconds_since(run_started);
  p["phase"] = v.phase;
  p["segment"] = v.segment, p["segments"] = v.segments, p["step"] = v.step, p["steps"] = v.steps;
  p["done"] = v.done, p["total"] = v.total;
  p["fraction"] = fraction;
  p["elapsedSeconds"] = elapsed;
  const std::optional<double> eta = eta_s_locked();
  p["etaSeconds"] = eta ? json(*eta) : json(nullptr);
  p["loss"] = v.loss && std::isfinite(*v.loss) ? json(*v.loss) : json(nullptr);
  return p;
}

json Job::to_json_locked() const {
  json j = {{"name", "jobs/" + id},
            {"id", id},
            {"state", state_name(state)},
            {"done", terminal(state)},
            {"createTime", rfc3339(create_time)},
            {"startTime", optional_time(start_time)},
            {"updateTime", rfc3339(update_time)},
            {"endTime", optional_time(end_time)},
            {"expireTime", optional_time(expire_time)},
            {"requestId", request_id.empty() ? json(nullptr) : json(request_id)},
            {"notify", notify_url.empty() ? json(nullptr) : json{{"url", notify_url}}},
            {"attempts", attempts},
            {"request", request_echo},
            {"queuePosition", state == JobState::Queued ? json(queue_position) : json(nullptr)},
            {"startEstimateSeconds", start_estimate_json(*this)},
            {"progress", state == JobState::Running || state == JobState::Cancelling ? progress_json_locked()
                                                                                     : json(nullptr)},
            {"error", nullptr},
            {"result", result}};
  if (error)
    j["error"] = {{"code", static_cast<int>(error->code)},
                  {"status", rpc_status_name(error->code)},
                  {"message", error->message},
                  {"fieldViolations", error->violations}};
  return j;
}

std::string Job::event_data_locked(const std::string& type) const {
  return (type == "progress" ? progress_json_locked() : to_json_locked()).dump(-1, ' ', false,
                                                                               json::error_handler_t::replace);
}

void Job::push_event_locked(const std::string& type) {
  push_locked({++last_seq, type, event_data_locked(type)});
}

void Job::push_log_locked(const std::string& severity, const std::string& message) {
  const int64_t seq = ++last_seq;
  const json data = {{"name", "jobs/" + id}, {"seq", seq}, {"severity", severity}, {"message", message}};
  push_locked({seq, "log", data.dump(-1, ' ', false, json::error_handler_t::replace)});
}

void Job::push_locked(JobEvent e) {
  events.push_back(std::move(e));
  while (events.size() > kEventRing) events.pop_front();
  changed.notify_all();
}

}  // namespace hoidini::server
