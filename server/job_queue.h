// The service's jobs and their queue (docs/http-api.md#execution): every job the server holds by
// id, a bounded FIFO of the queued ones, and the worker threads that run them one at a time each
// through api::Generator::run (worker.h). HTTP threads only submit, look up, cancel and delete;
// they never compute. Every transition is written to the JobStore before it is visible: a submit
// returns only once the job's record is on disk. At start-up the store's jobs come back: finished
// ones as they were, queued and interrupted running ones queued again in their order (a rerun gives
// the same bytes: the seed was resolved at acceptance), cancelling ones cancelled.
#pragma once

#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "generator.h"
#include "job.h"
#include "job_store.h"
#include "mesh_store.h"
#include "metrics.h"
#include "webhook.h"

namespace hoidini::server {

struct QueueConfig {
  int workers = 1;
  int threads_per_job = 1;
  int64_t capacity = 16;          // queued jobs; a submission beyond it is refused (QUEUE_FULL)
  double job_timeout_s = 3600;    // a running job past it fails DEADLINE_EXCEEDED
  double retention_s = 86400;     // a finished job's results are kept this long after it ended
  int64_t retention_jobs = 256;   // and at most this many finished jobs (the oldest go first)
  int64_t retention_bytes = int64_t{2} << 30;  // and at most this many bytes of results
  double tombstone_s = 7 * 86400;  // an expired job's record answers JOB_EXPIRED this long after it ended
  double mesh_retention_s = 7 * 86400;  // an uploaded mesh no job has used this long is removed
  double progress_interval_s = 0.2;            // progress events at most 5 per second
  // The workers' nice value (their OpenMP threads inherit it): the HTTP threads, at 0, get the cores
  // first when a request arrives during a job (docs/decisions.md "The service").
  int worker_nice = 10;
  api::JsonRequestLimits request_limits;       // what a job's body may ask (shown in /v1/info)
};

// Why a submission, cancel or delete was refused: the HTTP status, the reason (serving.md 7.4)
// and a message for people.
struct QueueRefusal {
  int status = 400;
  std::string reason, message;
  double retry_after_s = 0;  // > 0: a Retry-After header
};

struct Submission {
  std::string request_id;  // "" for none
  std::string notify_url;  // "" for none
  nlohmann::json body;     // the body less requestId, the seed resolved
  std::string body_hash;   // of the body as sent (less requestId), before the seed was drawn
  nlohmann::json request_echo;
};

class JobQueue {
 public:
  // `notifier` (may be null) sends the completion webhooks of the jobs that ask for one.
  JobQueue(JobStore& store, MeshStore& meshes, Metrics& metrics, QueueConfig config, Notifier* notifier = nullptr);
  ~JobQueue();

  // Loads the store's jobs (before start; warnings for records that could not be read).
  std::vector<std::string> restore();
  // Starts the workers on a loaded generator (the queue accepts jobs before that; they wait).
  void start(const api::Generator& generator);
  // Stops taking jobs from the queue; running jobs get `grace_s` to finish, then their cancel
  // token is set and they are left on disk as they were (QUEUED/RUNNING: the next start runs them).
  // Joins the workers.
  void shutdown(double grace_s);

  // A new job, or the existing one for the same requestId and body. nullopt with `refusal` filled
  // (REQUEST_ID_REUSED 409, QUEUE_FULL 429, STORAGE_UNAVAILABLE 503).
  std::shared_ptr<Job> submit(Submission s, QueueRefusal& refusal, bool& created);
  std::shared_ptr<Job> find(const std::string& id) const;
  // Newest first; `state` filters when set; `after` is the last id of the previous page.
  std::vector<std::shared_ptr<Job>> list(std::optional<JobState> state, const std::string& after, int64_t limit,
                                         bool& more) const;
  // QUEUED -> CANCELLED at once, RUNNING -> CANCELLING; cancelling or cancelled: no change.
  // Refused for SUCCEEDED / FAILED (JOB_ALREADY_TERMINAL).
  std::shared_ptr<Job> cancel(const std::string& id, QueueRefusal& refusal);
  // Removes a finished job and its files; refused unless terminal (JOB_NOT_TERMINAL). `event` names
  // the log line.
  bool remove(const std::string& id, QueueRefusal& refusal, const char* event = "job_deleted");
  // Applies retention now (also after every finished job): results past the limits go (their jobs
  // answer JOB_EXPIRED), and the records of jobs that ended over tombstone_s ago are forgotten (their
  // ids answer JOB_NOT_FOUND, their requestIds are free again).
  void expire();
  // Removes the uploaded meshes unused for mesh_retention_s that no queued or running job names (also
  // part of expire(), and after every upload).
  void expire_meshes();

  int64_t queued() const;
  int64_t busy() const { return busy_.load(); }
  const QueueConfig& config() const { return config_; }
  // Estimated seconds until a job queued now would start: the mean duration of recent jobs times
  // the jobs ahead, over the workers (the Retry-After of QUEUE_FULL).
  double wait_estimate_s() const;

 private:
  void worker_loop();
  // One job on this worker (worker.cpp): begin (QUEUED -> RUNNING, false when it was cancelled
  // meanwhile), execute (Generator::run with the progress relayed into the job's events, the result
  // stored; the error, if any), finish (the terminal state, or left RUNNING when the server stops).
  void run(const std::shared_ptr<Job>& job);
  bool begin(Job& job);
  api::JobHooks hooks(Job& job, bool& timed_out);
  std::optional<JobError> execute(Job& job, nlohmann::json& summary, bool& timed_out);
  void finish(Job& job, const std::optional<JobError>& error, nlohmann::json summary);
  // Moves the job to `to` (caller holds job->mutex), persists it, pushes the state or completed
  // event and counts it.
  void transition_locked(Job& job, JobState to);
  void persist_locked(const Job& job);
  // A job that turned terminal at its update_time: its end, its results' expiry, its webhook pending.
  void ended_locked(Job& job) const;
  // Each queued job's position and estimated start (caller holds mutex_): the workers' jobs end when
  // their own progress says (a job not yet stepping: the mean job less its time so far), an idle
  // worker is free now, and each queued job in order takes the first free worker for the mean job.
  void update_positions_locked();
  void forget_tombstones(Clock::time_point now);
  // The notifier ended the job's webhook delivery: no longer pending.
  void notified(const std::string& id);

  JobStore& store_;
  MeshStore& meshes_;
  Metrics& metrics_;
  QueueConfig config_;
  Notifier* notifier_;
  const api::Generator* generator_ = nullptr;

  mutable std::mutex mutex_;  // jobs_, by_request_, queue_, order, stopping_
  std::condition_variable work_;
  std::map<std::string, std::shared_ptr<Job>> jobs_;
  std::map<std::string, std::string> by_request_;  // requestId -> job id
  std::deque<std::shared_ptr<Job>> queue_;
  std::vector<std::shared_ptr<Job>> active_;  // taken by a worker, not yet finished
  int64_t next_sequence_ = 1;
  bool stopping_ = false;
  std::atomic<int64_t> busy_{0};
  double mean_job_s_ = 90;  // updated by finished jobs (an EWMA)
  std::vector<std::thread> workers_;
};

// A fresh job id: 26 characters of [a-z0-9] from the system's random source.
std::string new_job_id();

}  // namespace hoidini::server
