// The service's Prometheus metrics (docs/http-api.md#metrics), prefix hoidini_, served at /metrics
// in the text format by prometheus-cpp's TextSerializer on the server's own port. Every label value
// (state, phase, reason, code class) exists from the start at 0. Updated by the threads that see
// the event (HTTP threads, workers); reading them never waits on a worker.
#pragma once

#include <prometheus/counter.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "job.h"

namespace hoidini::server {

class Metrics {
 public:
  explicit Metrics(const std::string& version);
  void model_loaded(const std::string& model);  // hoidini_model_info{model}

  // One HTTP request: its route pattern ("/v1/jobs/{id}"), method, status and seconds.
  void request(const std::string& route, const std::string& method, int status, double seconds);
  void job_state(JobState from, JobState to);  // a transition (from == to: a new or loaded job)
  void job_gone(JobState state);               // a deleted job
  void job_created() { created_.Increment(); }
  void job_rejected(const std::string& reason);
  void queue_wait(double seconds) { queue_wait_.Observe(seconds); }
  void job_finished(JobState state, double seconds);
  void phase(const std::string& phase, double seconds);
  void dno_steps(double steps, double seconds);
  void queue(int64_t depth, int64_t capacity);
  void workers(int64_t total, int64_t busy);
  void worker_busy_seconds(double s) { worker_busy_seconds_.Increment(s); }
  void streams(int64_t open) { streams_.Set(double(open)); }
  void http_threads(int64_t n) { http_threads_.Set(double(n)); }
  // A handler starts or ends on an HTTP thread (an event stream's handler ends when its stream is set up).
  void handler_started() { http_busy_.Increment(); }
  void handler_ended() { http_busy_.Decrement(); }
  void results_retained(int64_t jobs, int64_t bytes);
  void ready(bool r) { ready_.Set(r ? 1 : 0); }

  // The text exposition of every metric.
  std::string serialize() const;

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Family<prometheus::Counter>& requests_;
  prometheus::Family<prometheus::Histogram>& request_seconds_;
  prometheus::Family<prometheus::Gauge>& jobs_;
  prometheus::Family<prometheus::Counter>& rejected_;
  prometheus::Family<prometheus::Counter>& finished_;
  prometheus::Family<prometheus::Histogram>& job_seconds_;
  prometheus::Family<prometheus::Histogram>& phase_seconds_;
  prometheus::Counter& created_;
  prometheus::Histogram& queue_wait_;
  prometheus::Counter& dno_steps_;
  prometheus::Counter& dno_seconds_;
  prometheus::Gauge& queue_depth_;
  prometheus::Gauge& queue_capacity_;
  prometheus::Gauge& workers_;
  prometheus::Gauge& workers_busy_;
  prometheus::Counter& worker_busy_seconds_;
  prometheus::Gauge& streams_;
  prometheus::Gauge& http_threads_;
  prometheus::Gauge& http_busy_;
  prometheus::Gauge& retained_jobs_;
  prometheus::Gauge& retained_bytes_;
  prometheus::Gauge& ready_;
  std::mutex mutex_;  // the label sets made on demand (route x method x code)
  std::map<std::string, prometheus::Counter*> request_counters_;
  std::map<std::string, prometheus::Histogram*> request_histograms_;
};

}  // namespace hoidini::server
