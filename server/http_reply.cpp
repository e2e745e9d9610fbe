#include "http_reply.h"

#include <cmath>

#include "hash.h"

namespace hoidini::server {

using nlohmann::json;

void reply_json(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(body.dump(-1, ' ', false, json::error_handler_t::replace), "application/json");
}

void reply_bytes(const httplib::Request& req, httplib::Response& res, std::string bytes, const std::string& type,
                 const std::string& cache_control, std::string etag) {
  if (etag.empty()) etag = etag_of(bytes);
  res.set_header("ETag", etag);
  res.set_header("Cache-Control", cache_control);
  if (req.get_header_value("If-None-Match") == etag) {
    res.status = 304;
    return;
  }
  res.status = -1;  // httplib's choice: 200, or 206 with Content-Range for a Range request
  res.set_content(std::move(bytes), type.c_str());
}

std::string etag_of(const std::string& bytes) {
  std::string etag = "\"";  // appended, not `"\"" + ...`: GCC 12 warns falsely (-Wrestrict) on that
  etag += api::hex64(api::fnv1a64(bytes));
  etag += '"';
  return etag;
}

const char* status_name(int s) {
  switch (s) {
    case 401: return "UNAUTHENTICATED";
    case 403: return "PERMISSION_DENIED";
    case 404: return "NOT_FOUND";
    case 405: return "UNIMPLEMENTED";
    case 409: return "ALREADY_EXISTS";
    case 429: return "RESOURCE_EXHAUSTED";
    case 499: return "CANCELLED";
    case 501: return "UNIMPLEMENTED";
    case 503: return "UNAVAILABLE";
    case 504: return "DEADLINE_EXCEEDED";
    default: return s >= 500 ? "INTERNAL" : "INVALID_ARGUMENT";
  }
}

void reply_error(httplib::Response& res, const ErrorReply& e) {
  json details = json::array();
  details.push_back({{"@type", "type.googleapis.com/google.rpc.ErrorInfo"},
                     {"reason", e.reason},
                     {"domain", kErrorDomain},
                     {"metadata", e.metadata}});
  if (!e.violations.empty()) {
    json v = json::array();
    for (const api::FieldViolation& f : e.violations) v.push_back({{"field", f.field}, {"description", f.description}});
    details.push_back({{"@type", "type.googleapis.com/google.rpc.BadRequest"}, {"fieldViolations", v}});
  }
  if (e.retry_after_s > 0) {
    const long s = std::max(1L, std::lround(std::ceil(e.retry_after_s)));
    details.push_back({{"@type", "type.googleapis.com/google.rpc.RetryInfo"}, {"retryDelay", std::to_string(s) + "s"}});
    res.set_header("Retry-After", std::to_string(s));
  }
  const bool precondition = e.reason == "JOB_ALREADY_TERMINAL" || e.reason == "JOB_NOT_TERMINAL" ||
                            e.reason == "JOB_NOT_SUCCEEDED";  // AIP-193: the state, not the request, is wrong
  reply_json(res, e.status,
             {{"error", {{"code", e.status}, {"message", e.message},
                         {"status", precondition ? "FAILED_PRECONDITION" : status_name(e.status)}, {"details", details}}}});
}

}  // namespace hoidini::server
