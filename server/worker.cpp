// The worker's side of the queue (job_queue.h): running one job through api::Generator::run, its
// progress into the job's events, its result into the store, and retention.
#include <algorithm>
#include <filesystem>
#include <numeric>
#include <set>

#include "job_queue.h"
#include "log.h"
#include "nn/check.h"

namespace hoidini::server {

using nlohmann::json;
using detail::concat;

namespace {

// The job's result as its record and GET show it: per sample its files and quality, the warnings,
// how the prompt was read, the timings (the files hold everything else).
json result_summary(const std::string& id, const api::GenerationResult& result, int64_t bytes) {
  json samples = json::array();
  const std::string base = "/v1/jobs/" + id;
  for (const api::SampleOutput& o : result.outputs) {
    const std::string k = o.name.substr(std::string("sample_").size());
    samples.push_back({{"name", o.name},
                       {"sample", o.sample},
                       {"jsonUri", base + "/samples/" + k + ".json"},
                       {"glbUri", base + "/samples/" + k + ".glb"},
                       {"glbSizeBytes", std::to_string(o.glb.size())},
                       {"frames", o.animation.frames},
                       {"metrics", o.json.value("metrics", json(nullptr))}});
  }
  return {{"samples", samples},
          {"lossesUri", base + "/losses.csv"},
          {"warnings", result.warnings},
          {"promptReading", result.provenance.value("prompt_reading", json(nullptr))},
          {"seed", result.provenance.contains("seed") ? json(result.provenance["seed"].dump()) : json(nullptr)},  // proto3: a string
          {"timings", result.timings},
          {"sizeBytes", std::to_string(bytes)}};
}

// A result that could not be written (write_output_folder removed what it had written; the log has
// why): RESOURCE_EXHAUSTED when the data folder's disk has less room than the result needs.
JobError store_failure(const std::string& dir, const api::GenerationResult& result) {
  int64_t need = 0;
  for (const api::SampleOutput& o : result.outputs) need += int64_t(o.glb.size() + o.json.dump().size());
  std::error_code ec;
  const std::filesystem::space_info disk = std::filesystem::space(dir, ec);
  if (!ec && int64_t(disk.available) < need)
    return {RpcCode::ResourceExhausted,
            concat("The server's disk is full: the result needs about ", need >> 10, " KiB and ", disk.available >> 10,
                   " KiB are free. Finished jobs are kept; submit again once there is room")};
  return {RpcCode::Internal, "The result could not be stored; the server's log says why"};
}

}  // namespace

void JobQueue::run(const std::shared_ptr<Job>& job) {
  Job& j = *job;
  if (!begin(j)) return;
  json summary;
  bool timed_out = false;
  const std::optional<JobError> error = execute(j, summary, timed_out);
  finish(j, error, std::move(summary));
}

bool JobQueue::begin(Job& j) {
  std::lock_guard lock(j.mutex);
  if (j.state != JobState::Queued) return false;  // cancelled while it was handed over
  ++j.attempts;
  j.start_time = Clock::now();
  j.run_started = std::chrono::steady_clock::now();
  j.progress.reset();
  metrics_.queue_wait(std::chrono::duration<double>(*j.start_time - j.create_time).count());
  transition_locked(j, JobState::Running);
  return true;
}

api::JobHooks JobQueue::hooks(Job& j, bool& timed_out) {
  struct Relay {  // the progress callback's state between steps
    std::chrono::steady_clock::time_point last_event = std::chrono::steady_clock::now() - std::chrono::hours(1);
    std::chrono::steady_clock::time_point last_step = std::chrono::steady_clock::now();
    std::string last_phase;
  };
  api::JobHooks h;
  h.cancel = &j.cancel;
  h.warning = [&j](const std::string& message) {
    std::lock_guard lock(j.mutex);
    j.push_log_locked("WARNING", message);
  };
  h.progress = [this, &j, &timed_out, r = std::make_shared<Relay>()](const api::JobProgress& p) {
    metrics_.dno_steps(1, seconds_since(r->last_step));
    r->last_step = std::chrono::steady_clock::now();
    if (seconds_since(j.run_started) > config_.job_timeout_s) timed_out = true, j.cancel.cancel();
    std::lock_guard lock(j.mutex);
    // The estimates run from this attempt's first step (the time before it is no step's).
    JobProgressView v{dno::phase_name(p.phase),
                      p.segment,
                      p.segments,
                      p.step,
                      p.steps,
                      p.done,
                      p.total,
                      p.work,
                      p.work_total,
                      std::nullopt,
                      j.progress ? j.progress->first_work : p.work,
                      j.progress ? j.progress->first_at : std::chrono::steady_clock::now()};
    if (!p.loss.empty()) v.loss = std::accumulate(p.loss.begin(), p.loss.end(), 0.0) / double(p.loss.size());
    j.progress = v;
    const bool due = seconds_since(r->last_event) >= config_.progress_interval_s ||
                     v.phase != r->last_phase || p.done == p.total;
    if (!due) return;
    r->last_event = std::chrono::steady_clock::now();
    r->last_phase = v.phase;
    j.push_event_locked("progress");
  };
  return h;
}

std::optional<JobError> JobQueue::execute(Job& j, json& summary, bool& timed_out) {
  std::vector<api::FieldViolation> violations;
  api::GenerationRequest request = api::request_from_json(
      j.body, violations, [&](const std::string& mesh_id) { return meshes_.get(mesh_id); }, config_.request_limits);
  request.threads = config_.threads_per_job;
  try {
    if (!violations.empty()) throw api::JobError(violations);
    const api::GenerationResult result = generator_->run(request, hooks(j, timed_out));
    int64_t bytes = 0;
    try {
      bytes = store_.write_result(j.id, result);
    } catch (const std::exception& e) {
      log_event("error", {{"event", "result_write_failed"}, {"job", j.id}, {"error", e.what()}});
      return store_failure(store_.dir(), result);
    }
    summary = result_summary(j.id, result, bytes);
    if (result.timings.contains("phases"))
      for (const auto& [phase, s] : result.timings["phases"].items())
        metrics_.phase(phase.substr(0, phase.size() - 2), s.get<double>());  // "phase1_s" -> "phase1"
    if (result.timings.contains("export_s")) metrics_.phase("export", result.timings["export_s"].get<double>());
    return std::nullopt;
  } catch (const api::JobError& e) {
    json v = json::array();
    for (const api::FieldViolation& f : e.violations()) v.push_back({{"field", f.field}, {"description", f.description}});
    switch (e.kind()) {
      case api::ErrorKind::InvalidArgument: return JobError{RpcCode::InvalidArgument, e.what(), v};
      case api::ErrorKind::Cancelled:
        return timed_out ? JobError{RpcCode::DeadlineExceeded,
                                    concat("The job ran past its time limit of ", config_.job_timeout_s, " s")}
                         : JobError{RpcCode::Cancelled, "Cancelled by the client"};
      case api::ErrorKind::Internal: return JobError{RpcCode::Internal, e.what()};
    }
    return JobError{RpcCode::Internal, e.what()};
  } catch (const std::exception& e) {
    return JobError{RpcCode::Internal, e.what()};
  }
}

void JobQueue::finish(Job& j, const std::optional<JobError>& error, json summary) {
  bool stopping;
  {
    std::lock_guard lock(mutex_);
    stopping = stopping_;
  }
  std::unique_lock lock(j.mutex);
  if (error && error->code == RpcCode::Cancelled && stopping && j.state == JobState::Running) {
    // The server is stopping, not the client: the record still says RUNNING, so the next start reruns it.
    log_event("info", {{"event", "job_interrupted"}, {"job", j.id}});
    return;
  }
  const double seconds = seconds_since(j.run_started);
  if (!error) {
    j.result = std::move(summary);
    j.error.reset();
    transition_locked(j, JobState::Succeeded);
    metrics_.job_finished(JobState::Succeeded, seconds);
    lock.unlock();  // the queue's lock is never taken under a job's (the order is queue, then job)
    std::lock_guard queue_lock(mutex_);
    mean_job_s_ = 0.7 * mean_job_s_ + 0.3 * seconds;
    return;
  }
  j.error = *error;
  const JobState to = error->code == RpcCode::Cancelled ? JobState::Cancelled : JobState::Failed;
  transition_locked(j, to);
  metrics_.job_finished(to, seconds);
  if (to == JobState::Failed)
    log_event("warning", {{"event", "job_failed"}, {"job", j.id}, {"code", rpc_status_name(error->code)},
                          {"error", error->message}});
}

void JobQueue::expire() {
  const Clock::time_point now = Clock::now();
  std::vector<std::shared_ptr<Job>> finished;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, job] : jobs_) {
      std::lock_guard job_lock(job->mutex);
      if (terminal(job->state) && !job->expired) finished.push_back(job);
    }
  }
  // Newest first: what is kept is a prefix.
  std::sort(finished.begin(), finished.end(), [](const auto& a, const auto& b) { return a->end_time > b->end_time; });
  int64_t kept = 0, bytes = 0;
  for (const std::shared_ptr<Job>& job : finished) {
    std::lock_guard job_lock(job->mutex);
    const int64_t size = job->result.is_object() ? std::stoll(job->result.value("sizeBytes", "0")) : 0;
    const bool old = job->expire_time && *job->expire_time <= now;
    if (!old && kept < config_.retention_jobs && bytes + size <= config_.retention_bytes) {
      ++kept, bytes += size;
      continue;
    }
    store_.remove_result(job->id);
    job->expired = true;
    job->result = nullptr;
    persist_locked(*job);
    log_event("info", {{"event", "job_expired"}, {"job", job->id}});
  }
  metrics_.results_retained(kept, bytes);
  forget_tombstones(now);
  expire_meshes();
}

void JobQueue::expire_meshes() {
  std::set<std::string> in_use;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, job] : jobs_) {
      std::lock_guard job_lock(job->mutex);
      if (terminal(job->state)) continue;
      const nlohmann::json& body = job->body;
      if (!body.is_object() || !body.contains("object")) continue;
      const nlohmann::json& object = body["object"];
      if (object.is_object() && object.contains("meshId") && object["meshId"].is_string())
        in_use.insert(object["meshId"].get<std::string>());
    }
  }
  for (const std::string& id : meshes_.expire(config_.mesh_retention_s, in_use))
    log_event("info", {{"event", "mesh_expired"}, {"mesh", id}});
}

void JobQueue::forget_tombstones(Clock::time_point now) {
  const Clock::duration ttl = seconds(config_.tombstone_s);
  std::vector<std::string> old;
  {
    std::lock_guard lock(mutex_);
    for (const auto& [id, job] : jobs_) {
      std::lock_guard job_lock(job->mutex);
      if (job->expired && job->end_time && *job->end_time + ttl <= now) old.push_back(id);
    }
  }
  for (const std::string& id : old) {
    QueueRefusal refusal;  // a tombstone is terminal: remove() refuses nothing here
    remove(id, refusal, "job_forgotten");
  }
}

}  // namespace hoidini::server
