// Writing responses: JSON bodies (proto3 JSON, invalid UTF-8 replaced so a response never breaks)
// and the one error envelope of every non-2xx answer (docs/http-api.md#errors, serving.md 7.4):
//   {"error": {"code": <http status>, "message", "status": <google.rpc code name>,
//              "details": [{"@type": ".../google.rpc.ErrorInfo", "reason", "domain", "metadata"},
//                          {"@type": ".../google.rpc.BadRequest", "fieldViolations": [...]},
//                          {"@type": ".../google.rpc.RetryInfo", "retryDelay": "30s"}]}}
// with a Retry-After header on 429 and 503.
#pragma once

#include <httplib.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "errors.h"

namespace hoidini::server {

inline constexpr const char* kErrorDomain = "hoidini.local";

void reply_json(httplib::Response& res, int status, const nlohmann::json& body);

struct ErrorReply {
  ErrorReply(int s, std::string r, std::string m, std::vector<api::FieldViolation> v = {}, double retry = 0)
      : status(s), reason(std::move(r)), message(std::move(m)), violations(std::move(v)), retry_after_s(retry) {}
  int status = 400;
  std::string reason;   // UPPER_SNAKE (QUEUE_FULL, JOB_NOT_FOUND, ...)
  std::string message;  // for people
  std::vector<api::FieldViolation> violations;
  double retry_after_s = 0;  // > 0: RetryInfo and Retry-After
  nlohmann::json metadata = nlohmann::json::object();
};
void reply_error(httplib::Response& res, const ErrorReply& e);

// Serves `bytes` as `type` with a strong ETag of their content (`etag` when the caller has it, else
// computed) and `cache_control`; answers 304 when the request's If-None-Match has that ETag, 206 with
// the part asked for to a Range request.
void reply_bytes(const httplib::Request& req, httplib::Response& res, std::string bytes, const std::string& type,
                 const std::string& cache_control, std::string etag = {});

// A strong ETag of `bytes`: their FNV-1a hash, quoted.
std::string etag_of(const std::string& bytes);

// The google.rpc code name of an HTTP status ("INVALID_ARGUMENT" for 400, ...).
const char* status_name(int http_status);

}  // namespace hoidini::server
