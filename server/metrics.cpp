#include "metrics.h"

#include <prometheus/text_serializer.h>

#include <chrono>

namespace hoidini::server {

namespace {

using prometheus::BuildCounter, prometheus::BuildGauge, prometheus::BuildHistogram;

const prometheus::Histogram::BucketBoundaries kRequestBuckets = {0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025,
                                                                 0.05,   0.1,   0.25,   0.5,   1,    2.5, 5, 10, 30};
// Jobs take seconds (a quick inference_only job) to tens of minutes (the paper profile).
const prometheus::Histogram::BucketBoundaries kJobBuckets = {1, 2.5, 5, 10, 20, 30, 60, 90, 120, 180, 300, 600, 1200, 3600};
const char* const kPhases[] = {"phase0", "phase1", "phase2", "single", "guidance", "phase3", "export"};
const char* const kRejections[] = {"QUEUE_FULL", "INVALID_ARGUMENT", "NOT_READY", "SHUTTING_DOWN", "REQUEST_ID_REUSED",
                                   "STORAGE_UNAVAILABLE", "PAYLOAD_TOO_LARGE", "INVALID_JSON"};

double unix_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

Metrics::Metrics(const std::string& version)
    : registry_(std::make_shared<prometheus::Registry>()),
      requests_(BuildCounter().Name("hoidini_http_requests_total").Help("HTTP requests by route, method and status code").Register(*registry_)),
      request_seconds_(BuildHistogram().Name("hoidini_http_request_duration_seconds").Help("HTTP request handling time by route (streams excluded)").Register(*registry_)),
      jobs_(BuildGauge().Name("hoidini_jobs").Help("Jobs the server holds, by state").Register(*registry_)),
      rejected_(BuildCounter().Name("hoidini_jobs_rejected_total").Help("Job submissions refused, by reason").Register(*registry_)),
      finished_(BuildCounter().Name("hoidini_jobs_finished_total").Help("Jobs that reached a terminal state, by state").Register(*registry_)),
      job_seconds_(BuildHistogram().Name("hoidini_job_duration_seconds").Help("Running time of finished jobs, by final state").Register(*registry_)),
      phase_seconds_(BuildHistogram().Name("hoidini_job_phase_duration_seconds").Help("Time of each phase of a job (phase0: plain sampling, phase1/phase2: DNO, phase3: grasp refinement, export)").Register(*registry_)),
      created_(BuildCounter().Name("hoidini_jobs_created_total").Help("Jobs accepted").Register(*registry_).Add({})),
      queue_wait_(BuildHistogram().Name("hoidini_job_queue_wait_seconds").Help("Time from acceptance to start").Register(*registry_).Add({}, kJobBuckets)),
      dno_steps_(BuildCounter().Name("hoidini_dno_steps_total").Help("Denoiser, DNO and refinement steps run").Register(*registry_).Add({})),
      dno_seconds_(BuildCounter().Name("hoidini_dno_seconds_total").Help("Seconds spent in those steps").Register(*registry_).Add({})),
      queue_depth_(BuildGauge().Name("hoidini_queue_depth").Help("Jobs waiting in the queue").Register(*registry_).Add({})),
      queue_capacity_(BuildGauge().Name("hoidini_queue_capacity").Help("The queue's capacity").Register(*registry_).Add({})),
      workers_(BuildGauge().Name("hoidini_workers").Help("Worker threads").Register(*registry_).Add({})),
      workers_busy_(BuildGauge().Name("hoidini_workers_busy").Help("Workers running a job").Register(*registry_).Add({})),
      worker_busy_seconds_(BuildCounter().Name("hoidini_worker_busy_seconds_total").Help("Seconds workers spent running jobs").Register(*registry_).Add({})),
      streams_(BuildGauge().Name("hoidini_sse_streams").Help("Open event streams and long polls").Register(*registry_).Add({})),
      http_threads_(BuildGauge().Name("hoidini_http_threads").Help("HTTP threads (--http-threads)").Register(*registry_).Add({})),
      http_busy_(BuildGauge().Name("hoidini_http_threads_busy").Help("HTTP threads running a handler").Register(*registry_).Add({})),
      retained_jobs_(BuildGauge().Name("hoidini_results_retained").Help("Finished jobs whose results are kept").Register(*registry_).Add({})),
      retained_bytes_(BuildGauge().Name("hoidini_results_retained_bytes").Help("Bytes of the kept results").Register(*registry_).Add({})),
      ready_(BuildGauge().Name("hoidini_ready").Help("1 when the model is loaded and the server takes jobs").Register(*registry_).Add({})) {
  BuildGauge().Name("hoidini_build_info").Help("The server's version").Register(*registry_)
      .Add({{"version", version}}).Set(1);
  BuildGauge().Name("process_start_time_seconds").Help("Start time of the process since the Unix epoch").Register(*registry_)
      .Add({}).Set(unix_seconds());
  for (int s = 0; s < kJobStates; ++s) {
    jobs_.Add({{"state", state_name(JobState(s))}});
    if (terminal(JobState(s))) {
      finished_.Add({{"state", state_name(JobState(s))}});
      job_seconds_.Add({{"state", state_name(JobState(s))}}, kJobBuckets);
    }
  }
  for (const char* p : kPhases) phase_seconds_.Add({{"phase", p}}, kJobBuckets);
  for (const char* r : kRejections) rejected_.Add({{"reason", r}});
}

void Metrics::request(const std::string& route, const std::string& method, int status, double seconds) {
  const std::string code = std::to_string(status);
  std::lock_guard lock(mutex_);
  prometheus::Counter*& c = request_counters_[route + " " + method + " " + code];
  if (!c) c = &requests_.Add({{"route", route}, {"method", method}, {"code", code}});
  c->Increment();
  if (seconds < 0) return;  // a stream: its duration is the job's, not the server's
  prometheus::Histogram*& h = request_histograms_[route + " " + method];
  if (!h) h = &request_seconds_.Add({{"route", route}, {"method", method}}, kRequestBuckets);
  h->Observe(seconds);
}

void Metrics::job_state(JobState from, JobState to) {
  if (from != to) jobs_.Add({{"state", state_name(from)}}).Decrement();
  jobs_.Add({{"state", state_name(to)}}).Increment();
}

void Metrics::model_loaded(const std::string& model) {
  BuildGauge().Name("hoidini_model_info").Help("The loaded model (its file and hash)").Register(*registry_)
      .Add({{"model", model}}).Set(1);
}

void Metrics::job_gone(JobState state) { jobs_.Add({{"state", state_name(state)}}).Decrement(); }

void Metrics::job_rejected(const std::string& reason) { rejected_.Add({{"reason", reason}}).Increment(); }

void Metrics::job_finished(JobState state, double seconds) {
  finished_.Add({{"state", state_name(state)}}).Increment();
  if (seconds >= 0) job_seconds_.Add({{"state", state_name(state)}}, kJobBuckets).Observe(seconds);
}

void Metrics::phase(const std::string& phase, double seconds) {
  phase_seconds_.Add({{"phase", phase}}, kJobBuckets).Observe(seconds);
}

void Metrics::dno_steps(double steps, double seconds) {
  dno_steps_.Increment(steps);
  dno_seconds_.Increment(seconds);
}

void Metrics::queue(int64_t depth, int64_t capacity) {
  queue_depth_.Set(double(depth));
  queue_capacity_.Set(double(capacity));
}

void Metrics::workers(int64_t total, int64_t busy) {
  workers_.Set(double(total));
  workers_busy_.Set(double(busy));
}

void Metrics::results_retained(int64_t jobs, int64_t bytes) {
  retained_jobs_.Set(double(jobs));
  retained_bytes_.Set(double(bytes));
}

std::string Metrics::serialize() const { return prometheus::TextSerializer().Serialize(registry_->Collect()); }

}  // namespace hoidini::server
