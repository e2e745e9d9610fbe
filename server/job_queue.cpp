#include "job_queue.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <functional>
#include <queue>
#include <random>

#include "log.h"
#include "nn/check.h"

namespace hoidini::server {

using nlohmann::json;
using detail::concat;

std::string new_job_id() {
  static const char kAlphabet[] = "abcdefghijklmnopqrstuvwxyz0123456789";
  std::random_device rd;  // /dev/urandom
  std::string id;
  for (int i = 0; i < 26; ++i) id += kAlphabet[rd() % 36];
  return id;
}

JobQueue::JobQueue(JobStore& store, MeshStore& meshes, Metrics& metrics, QueueConfig config, Notifier* notifier)
    : store_(store), meshes_(meshes), metrics_(metrics), config_(config), notifier_(notifier) {
  metrics_.queue(0, config_.capacity);
  metrics_.workers(config_.workers, 0);
  if (notifier_) notifier_->on_done([this](const std::string& id) { notified(id); });
}

JobQueue::~JobQueue() {
  if (notifier_) notifier_->on_done(nullptr);
  shutdown(0);
}

void JobQueue::notified(const std::string& id) {
  const std::shared_ptr<Job> job = find(id);
  if (!job) return;  // deleted meanwhile
  std::lock_guard job_lock(job->mutex);
  job->notify_pending = false;
  persist_locked(*job);
}

std::vector<std::string> JobQueue::restore() {
  std::vector<std::string> warnings;
  std::vector<std::shared_ptr<Job>> jobs = store_.load(warnings);
  std::lock_guard lock(mutex_);
  for (std::shared_ptr<Job>& job : jobs) {
    std::lock_guard job_lock(job->mutex);
    next_sequence_ = std::max(next_sequence_, job->sequence + 1);
    if (job->state == JobState::Running || job->state == JobState::Queued) {
      job->state = JobState::Queued;  // an interrupted run starts again from the beginning
      job->start_time.reset();
      queue_.push_back(job);
    } else if (job->state == JobState::Cancelling) {
      job->state = JobState::Cancelled;
      job->update_time = Clock::now();
      ended_locked(*job);
      job->error = JobError{RpcCode::Cancelled, "Cancelled by the client (the server restarted while it stopped)"};
      persist_locked(*job);
    }
    // A webhook the last run did not get to deliver (or this restart's cancel's).
    if (job->notify_pending && notifier_) notifier_->send(job->notify_url, job->id, job->event_data_locked("completed"));
    metrics_.job_state(job->state, job->state);
    if (!job->request_id.empty()) by_request_[job->request_id] = job->id;
    jobs_[job->id] = job;
  }
  update_positions_locked();
  // Event ids go on above every id the job's streams had before the restart: they were numbered
  // from 1 at that start, at most a few per second, so the current time in microseconds is above them.
  const int64_t base = std::chrono::duration_cast<std::chrono::microseconds>(Clock::now().time_since_epoch()).count();
  for (std::shared_ptr<Job>& job : jobs) {
    std::lock_guard job_lock(job->mutex);
    job->last_seq = std::max(job->last_seq, base);
    job->push_event_locked(terminal(job->state) ? "completed" : "state");  // a replay of a finished job ends
  }
  metrics_.queue(int64_t(queue_.size()), config_.capacity);
  return warnings;
}

void JobQueue::start(const api::Generator& generator) {
  std::lock_guard lock(mutex_);
  generator_ = &generator;
  for (int i = 0; i < config_.workers; ++i) workers_.emplace_back([this] { worker_loop(); });
}

void JobQueue::shutdown(double grace_s) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ && workers_.empty()) return;
    stopping_ = true;
  }
  work_.notify_all();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(grace_s);
  while (busy_.load() > 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  if (busy_.load() > 0) {
    std::lock_guard lock(mutex_);
    for (auto& [id, job] : jobs_) {
      std::lock_guard job_lock(job->mutex);
      if (job->state == JobState::Running) job->cancel.cancel();  // left RUNNING on disk: rerun at the next start
    }
  }
  for (std::thread& t : workers_) t.join();
  workers_.clear();
}

void JobQueue::persist_locked(const Job& job) {
  try {
    store_.write_record_locked(job);
  } catch (const std::exception& e) {  // the disk: the job stays as it is in memory and on disk before
    log_event("error", {{"event", "job_record_write_failed"}, {"job", job.id}, {"error", e.what()}});
  }
}

void JobQueue::ended_locked(Job& job) const {
  job.end_time = job.update_time;
  job.expire_time = *job.end_time + seconds(config_.retention_s);
  job.notify_pending = !job.notify_url.empty();
}

void JobQueue::transition_locked(Job& job, JobState to) {
  const JobState from = job.state;
  job.state = to;
  job.update_time = Clock::now();
  if (terminal(to)) ended_locked(job);
  persist_locked(job);
  metrics_.job_state(from, to);
  job.push_event_locked(terminal(to) ? "completed" : "state");
  if (terminal(to) && notifier_ && !job.notify_url.empty())
    notifier_->send(job.notify_url, job.id, job.events.back().data);
  log_event("info", {{"event", "job_state"}, {"job", job.id}, {"from", state_name(from)}, {"to", state_name(to)},
                     {"requestId", job.request_id}});
}

void JobQueue::update_positions_locked() {
  const auto now = std::chrono::steady_clock::now();
  std::priority_queue<double, std::vector<double>, std::greater<double>> free_in;  // s, per worker
  for (const std::shared_ptr<Job>& j : active_) {
    std::lock_guard lock(j->mutex);
    const double ran =
        j->state == JobState::Queued ? 0 : std::chrono::duration<double>(now - j->run_started).count();
    free_in.push(j->eta_s_locked().value_or(std::max(0.0, mean_job_s_ - ran)));
  }
  for (size_t w = active_.size(); w < size_t(std::max(1, config_.workers)); ++w) free_in.push(0);
  int64_t k = 0;
  for (const std::shared_ptr<Job>& j : queue_) {
    const double start = free_in.top();
    free_in.pop();
    free_in.push(start + mean_job_s_);
    std::lock_guard lock(j->mutex);
    j->queue_position = k++;
    j->start_estimate = now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                  std::chrono::duration<double>(start));
  }
}

std::shared_ptr<Job> JobQueue::submit(Submission s, QueueRefusal& refusal, bool& created) {
  created = false;
  std::lock_guard lock(mutex_);
  if (!s.request_id.empty()) {
    if (auto it = by_request_.find(s.request_id); it != by_request_.end()) {
      std::shared_ptr<Job> job = jobs_.at(it->second);
      if (job->body_hash == s.body_hash) return job;
      refusal = {409, "REQUEST_ID_REUSED", "requestId '" + s.request_id + "' was used with another body"};
      metrics_.job_rejected(refusal.reason);
      return nullptr;
    }
  }
  if (stopping_) {
    refusal = {503, "SHUTTING_DOWN", "The server is shutting down; submit again after it restarts", 5};
    metrics_.job_rejected(refusal.reason);
    return nullptr;
  }
  if (static_cast<int64_t>(queue_.size()) >= config_.capacity) {
    refusal = {429, "QUEUE_FULL",
               concat("The job queue is full (", queue_.size(), "/", config_.capacity, " queued)"),
               std::max(1.0, wait_estimate_s() / std::max<double>(1, double(queue_.size())))};
    metrics_.job_rejected(refusal.reason);
    return nullptr;
  }
  auto job = std::make_shared<Job>();
  job->id = new_job_id();
  job->request_id = s.request_id;
  job->notify_url = s.notify_url;
  job->body_hash = s.body_hash;
  job->body = std::move(s.body);
  job->request_echo = std::move(s.request_echo);
  job->create_time = job->update_time = Clock::now();
  job->sequence = next_sequence_;
  {
    std::lock_guard job_lock(job->mutex);
    try {
      store_.write_record_locked(*job);  // on disk before anyone hears of it
    } catch (const std::exception& e) {
      log_event("error", {{"event", "job_record_write_failed"}, {"job", job->id}, {"error", e.what()}});
      store_.remove_job(job->id);
      refusal = {503, "STORAGE_UNAVAILABLE", "The server cannot store the job now (its data folder is not writable)", 30};
      metrics_.job_rejected(refusal.reason);
      return nullptr;
    }
  }
  ++next_sequence_;
  jobs_[job->id] = job;
  if (!job->request_id.empty()) by_request_[job->request_id] = job->id;
  queue_.push_back(job);
  update_positions_locked();
  {
    std::lock_guard job_lock(job->mutex);
    job->push_event_locked("state");  // with its queue position
  }
  metrics_.job_created();
  metrics_.job_state(JobState::Queued, JobState::Queued);
  metrics_.queue(int64_t(queue_.size()), config_.capacity);
  log_event("info", {{"event", "job_state"}, {"job", job->id}, {"to", "QUEUED"}, {"requestId", job->request_id}});
  created = true;
  work_.notify_one();
  return job;
}

std::shared_ptr<Job> JobQueue::find(const std::string& id) const {
  std::lock_guard lock(mutex_);
  auto it = jobs_.find(id);
  return it == jobs_.end() ? nullptr : it->second;
}

std::vector<std::shared_ptr<Job>> JobQueue::list(std::optional<JobState> state, const std::string& after, int64_t limit,
                                                 bool& more) const {
  std::vector<std::shared_ptr<Job>> all;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, job] : jobs_) all.push_back(job);
  }
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a->sequence > b->sequence; });
  std::vector<std::shared_ptr<Job>> page;
  bool started = after.empty();
  more = false;
  for (const std::shared_ptr<Job>& j : all) {
    if (!started) {
      started = j->id == after;
      continue;
    }
    {
      std::lock_guard lock(j->mutex);
      if (j->expired || (state && j->state != *state)) continue;
    }
    if (static_cast<int64_t>(page.size()) == limit) {
      more = true;
      break;
    }
    page.push_back(j);
  }
  return page;
}

std::shared_ptr<Job> JobQueue::cancel(const std::string& id, QueueRefusal& refusal) {
  std::lock_guard lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) {
    refusal = {404, "JOB_NOT_FOUND", "No job '" + id + "'"};
    return nullptr;
  }
  std::shared_ptr<Job> job = it->second;
  const auto queued = std::find(queue_.begin(), queue_.end(), job);
  if (queued != queue_.end()) {  // out of the queue first: the jobs behind it move up
    queue_.erase(queued);
    update_positions_locked();
  }
  std::lock_guard job_lock(job->mutex);
  switch (job->state) {
    case JobState::Queued:
      job->error = JobError{RpcCode::Cancelled, "Cancelled by the client"};
      transition_locked(*job, JobState::Cancelled);
      metrics_.job_finished(JobState::Cancelled, -1);
      metrics_.queue(int64_t(queue_.size()), config_.capacity);
      break;
    case JobState::Running:
      job->cancel.cancel();
      transition_locked(*job, JobState::Cancelling);
      break;
    case JobState::Cancelling:
    case JobState::Cancelled: break;
    case JobState::Succeeded:
    case JobState::Failed:
      refusal = {400, "JOB_ALREADY_TERMINAL", concat("Job '", id, "' already ended ", state_name(job->state))};
      return nullptr;
  }
  return job;
}

bool JobQueue::remove(const std::string& id, QueueRefusal& refusal, const char* event) {
  std::lock_guard lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) {
    refusal = {404, "JOB_NOT_FOUND", "No job '" + id + "'"};
    return false;
  }
  std::shared_ptr<Job> job = it->second;
  {
    std::lock_guard job_lock(job->mutex);
    if (!terminal(job->state)) {
      refusal = {400, "JOB_NOT_TERMINAL", concat("Job '", id, "' is ", state_name(job->state), "; cancel it first")};
      return false;
    }
    metrics_.job_gone(job->state);
  }
  store_.remove_job(id);
  if (!job->request_id.empty()) by_request_.erase(job->request_id);
  jobs_.erase(it);
  log_event("info", {{"event", event}, {"job", id}});
  return true;
}

int64_t JobQueue::queued() const {
  std::lock_guard lock(mutex_);
  return int64_t(queue_.size());
}

double JobQueue::wait_estimate_s() const {
  return mean_job_s_ * double(queue_.size()) / std::max(1, config_.workers);
}

void JobQueue::worker_loop() {
  // Linux's nice is per thread; the OpenMP threads this one starts inherit it.
  if (setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), config_.worker_nice) != 0)
    log_event("warning", {{"event", "worker_nice_failed"}, {"nice", config_.worker_nice}});
  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock lock(mutex_);
      work_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      job = queue_.front();
      queue_.pop_front();
      active_.push_back(job);
      update_positions_locked();
      metrics_.queue(int64_t(queue_.size()), config_.capacity);
    }
    const int64_t busy = ++busy_;
    metrics_.workers(config_.workers, busy);
    const auto t0 = std::chrono::steady_clock::now();
    run(job);
    {
      std::lock_guard lock(mutex_);  // the mean job is updated by now: the estimates follow it
      active_.erase(std::find(active_.begin(), active_.end(), job));
      update_positions_locked();
    }
    const double s = seconds_since(t0);
    metrics_.worker_busy_seconds(s);
    metrics_.workers(config_.workers, --busy_);
    expire();
  }
}

}  // namespace hoidini::server
