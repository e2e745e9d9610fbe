// One job of the service (docs/http-api.md#jobs): its accepted request, its state machine, its
// progress and the events its streams replay. Shared by the HTTP threads (reads, cancel), the queue
// and the worker running it; every field is guarded by `mutex`, and `changed` is notified on every
// new event. States: QUEUED -> RUNNING -> SUCCEEDED | FAILED, QUEUED -> CANCELLED,
// RUNNING -> CANCELLING -> CANCELLED (or SUCCEEDED/FAILED when it finished first). Terminal states
// never change. The wire form (to_json) is proto3 JSON: lowerCamelCase, RFC 3339 times, null when unset.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "cancel_token.h"

namespace hoidini::server {

using Clock = std::chrono::system_clock;
// A duration in (fractional) seconds, as the flags give them.
inline Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

enum class JobState { Queued, Running, Cancelling, Succeeded, Failed, Cancelled };
inline constexpr int kJobStates = 6;
const char* state_name(JobState s);  // "QUEUED", ...
std::optional<JobState> parse_state(const std::string& name);
bool terminal(JobState s);

// google.rpc.Code values the jobs' errors use.
enum class RpcCode { Cancelled = 1, InvalidArgument = 3, DeadlineExceeded = 4, ResourceExhausted = 8,
                     Internal = 13, Unavailable = 14 };
const char* rpc_status_name(RpcCode c);  // "CANCELLED", ...

struct JobError {
  RpcCode code = RpcCode::Internal;
  std::string message;
  nlohmann::json violations = nlohmann::json::array();  // [{field, description}] for InvalidArgument
};

// Where a running job is: the step counts of dno::pipeline_steps and its work (the steps weighted by
// their cost, api::JobProgress), for the fraction and the estimate of the time left.
struct JobProgressView {
  std::string phase;  // dno::phase_name
  int64_t segment = 0, segments = 0, step = 0, steps = 0, done = 0, total = 0;
  double work = 0, work_total = 0;
  std::optional<double> loss;  // the mean over samples of the step's task loss (none in plain sampling)
  double first_work = 0;       // the work and the time at this attempt's first step
  std::chrono::steady_clock::time_point first_at;
};

// An event of the job's stream: `type` is state, progress, log or completed; `data` its JSON text.
struct JobEvent {
  int64_t seq = 0;
  std::string type, data;
};

struct Job {
  // Set at acceptance, never changed.
  std::string id;
  std::string request_id;       // the client's requestId, "" when none
  std::string notify_url;       // the completion webhook (webhook.h), "" when none
  std::string body_hash;        // of the accepted body (less requestId): the idempotency check
  nlohmann::json body;          // the accepted body, the seed resolved (what a rerun runs)
  nlohmann::json request_echo;  // api::GenerationRequest::to_json() of it (no mesh bytes)
  Clock::time_point create_time;
  int64_t sequence = 0;         // acceptance order (the queue's, across restarts)

  mutable std::mutex mutex;
  std::condition_variable changed;  // notified on every event and state change
  JobState state = JobState::Queued;
  std::optional<Clock::time_point> start_time, end_time, expire_time;
  Clock::time_point update_time;
  bool notify_pending = false;  // terminal with a webhook not yet delivered (nor given up on): resent at start
  std::chrono::steady_clock::time_point run_started;  // of this attempt, for the estimate
  int64_t attempts = 0;          // runs started (a restart runs an interrupted job again)
  std::optional<JobProgressView> progress;
  std::optional<JobError> error;
  nlohmann::json result;         // null until SUCCEEDED: samples, warnings, timings
  bool expired = false;          // retention removed it: GET answers JOB_EXPIRED
  api::CancelToken cancel;
  int64_t queue_position = -1;   // while QUEUED, written by the queue under its lock, read here
  std::chrono::steady_clock::time_point start_estimate;  // while QUEUED: when it should start (the same)

  // Events for the streams (the last kEventRing), numbered from 1.
  static constexpr size_t kEventRing = 1024;
  std::deque<JobEvent> events;
  int64_t last_seq = 0;

  // The wire form (caller holds `mutex`).
  nlohmann::json to_json_locked() const;
  nlohmann::json to_json() const {
    std::lock_guard lock(mutex);
    return to_json_locked();
  }
  // An event's data: the progress for "progress", else the job's snapshot (caller holds `mutex`).
  std::string event_data_locked(const std::string& type) const;
  // Appends an event with event_data_locked(type) (caller holds `mutex`) and notifies the streams.
  void push_event_locked(const std::string& type);
  // Appends a `log` event ({name, seq, severity, message}; caller holds `mutex`): the job's warnings
  // as it starts.
  void push_log_locked(const std::string& severity, const std::string& message);
  // The progress event's data (caller holds `mutex`).
  nlohmann::json progress_json_locked() const;
  // Seconds this attempt has left: the time since its first step per work done since then, times the
  // work left (the steps weighted by their cost); nullopt before its second step (caller holds
  // `mutex`).
  std::optional<double> eta_s_locked() const;

 private:
  void push_locked(JobEvent e);  // into the ring, and notifies the streams
};

// Seconds from t to now.
double seconds_since(std::chrono::steady_clock::time_point t);

// RFC 3339 UTC with milliseconds ("2026-12-23T18:00:00.123Z").
std::string rfc3339(Clock::time_point t);
std::optional<Clock::time_point> parse_rfc3339(const std::string& s);

}  // namespace hoidini::server
