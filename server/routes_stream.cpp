// GET /v1/jobs/{id}:streamEvents: the job's events as Server-Sent Events (docs/http-api.md#events).
// First `retry: 3000`, then a `state` snapshot (or, with a Last-Event-ID still in the job's ring,
// the events after it), then every new event as it happens (`progress` at most ~5 Hz), a `: ping`
// comment when nothing was sent for the heartbeat interval, and `completed` last, after which the
// stream ends. A reconnect after `completed` gets 204 (EventSource stops). While the server drains,
// open streams get an `error` event and end. Streams and :wait count against --max-streams
// together (429 beyond); the provider waits on the job with a timeout of at most 1 s, so a gone
// client, a drain or a stop is noticed within a second.
#include "log.h"
#include "service.h"

namespace hoidini::server {

using nlohmann::json;
using detail::concat;

namespace {

std::string sse(const JobEvent& e) { return "id: " + std::to_string(e.seq) + "\nevent: " + e.type + "\ndata: " + e.data + "\n\n"; }

// The Last-Event-ID header as a number, -1 when absent or not a plain decimal.
int64_t last_event_id(const httplib::Request& req) {
  const std::string s = req.get_header_value("Last-Event-ID");
  if (s.empty() || s.size() > 18 || !std::all_of(s.begin(), s.end(), ::isdigit)) return -1;
  return std::stoll(s);
}

}  // namespace

void Service::install_stream_routes() {
  http_.Get(R"(/v1/jobs/([a-z0-9][a-z0-9-]{1,63}):streamEvents)",
            handle("/v1/jobs/{id}:streamEvents", [this](const httplib::Request& req, httplib::Response& res) {
    const std::shared_ptr<Job> job = job_or_404(req.matches[1], res);
    if (!job) return;
    const int64_t last = last_event_id(req);
    {
      std::lock_guard lock(job->mutex);
      if (terminal(job->state) && last >= job->last_seq) {
        res.status = 204;  // it is over and the client has seen the end
        return;
      }
    }
    if (streams_.fetch_add(1) >= config_.max_streams) {
      streams_.fetch_sub(1);
      return reply_error(res, {429, "TOO_MANY_STREAMS", concat("At most ", config_.max_streams, " streams and waits at once"), {}, 5});
    }
    metrics_.streams(streams_.load());
    res.status = 200;
    res.set_header("Cache-Control", "no-cache");
    res.set_header("X-Accel-Buffering", "no");
    struct Cursor {
      int64_t sent = -1;  // the last seq written; -1: nothing yet
      bool opened = false, finished = false;
      std::chrono::steady_clock::time_point last_write = std::chrono::steady_clock::now();
    };
    auto cursor = std::make_shared<Cursor>();
    // Exactly "text/event-stream": 0.11.4 compresses any other text/* type, which would hold the events back.
    res.set_chunked_content_provider(
        "text/event-stream",
        [this, job, last, cursor](size_t, httplib::DataSink& sink) {
          try {
            std::string out;
            if (!cursor->opened) {
              cursor->opened = true;
              out = "retry: 3000\n\n";
              std::lock_guard lock(job->mutex);
              const bool replay = last >= 0 && !job->events.empty() && job->events.front().seq <= last + 1 &&
                                  last <= job->last_seq;
              if (replay) {
                cursor->sent = last;
              } else {  // a fresh snapshot under the newest id
                const std::string type = terminal(job->state) ? "completed" : "state";
                const JobEvent snapshot{job->last_seq, type, job->event_data_locked(type)};
                cursor->finished = terminal(job->state);
                out += sse(snapshot);
                cursor->sent = job->last_seq;
              }
            }
            if (!cursor->finished) {
              std::unique_lock lock(job->mutex);
              if (job->last_seq <= cursor->sent && out.empty())
                job->changed.wait_for(lock, std::chrono::milliseconds(500));
              for (const JobEvent& e : job->events) {
                if (e.seq <= cursor->sent) continue;
                out += sse(e);
                cursor->sent = e.seq;
                if (e.type == "completed") cursor->finished = true;
              }
            }
            const auto now = std::chrono::steady_clock::now();
            if (out.empty() && now - cursor->last_write > std::chrono::duration<double>(config_.heartbeat_s)) out = ": ping\n\n";
            if (draining_ && !cursor->finished) {
              out += "event: error\ndata: {\"code\":14,\"status\":\"UNAVAILABLE\",\"message\":\"Server shutting down\"}\n\n";
              cursor->finished = true;
            }
            if (!out.empty()) {
              if (!sink.write(out.data(), out.size())) return false;
              cursor->last_write = now;
            } else if (!sink.is_writable()) {
              return false;  // the client left
            }
            if (cursor->finished) sink.done();
            return true;
          } catch (...) {
            return false;  // an exception here would terminate the process (0.11.4)
          }
        },
        [this](bool) { metrics_.streams(streams_.fetch_sub(1) - 1); });
  }, false, true));
}

}  // namespace hoidini::server
