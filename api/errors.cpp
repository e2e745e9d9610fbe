#include "errors.h"

namespace hoidini::api {

namespace {

std::string join(const std::vector<FieldViolation>& violations) {
  std::string s;
  for (const FieldViolation& v : violations) s += (s.empty() ? "" : "; ") + violation_text(v);
  return s.empty() ? "invalid request" : s;
}

}  // namespace

const char* error_kind_name(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::InvalidArgument: return "INVALID_ARGUMENT";
    case ErrorKind::Cancelled: return "CANCELLED";
    case ErrorKind::Internal: return "INTERNAL";
  }
  return "INTERNAL";
}

JobError::JobError(ErrorKind kind, const std::string& message, std::vector<FieldViolation> violations)
    : std::runtime_error(message), kind_(kind), violations_(std::move(violations)) {}

JobError::JobError(std::vector<FieldViolation> violations)
    : std::runtime_error(join(violations)), kind_(ErrorKind::InvalidArgument), violations_(std::move(violations)) {}

std::string violation_text(const FieldViolation& v) {
  return v.field.empty() ? v.description : v.field + " " + v.description;
}

}  // namespace hoidini::api
