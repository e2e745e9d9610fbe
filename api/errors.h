// The job layer's errors: what a caller (the command line, the service) can tell apart.
//   InvalidArgument  the request is wrong; `violations` names each field in the request's own terms
//                    (the JSON mapping's lowerCamelCase paths: "frames", "dno.steps[1]",
//                    "goals[0].frame") with a description that reads after the field's name.
//   Cancelled        the caller's CancelToken stopped the job; nothing was produced.
//   Internal         anything else (a broken invariant, a failed allocation): not the caller's fault.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace hoidini::api {

struct FieldViolation {
  std::string field;        // "dno.steps[1]"; "" for the request as a whole
  std::string description;  // "must be in [1, 5000], got 0"
  bool operator==(const FieldViolation&) const = default;
};

enum class ErrorKind { InvalidArgument, Cancelled, Internal };
const char* error_kind_name(ErrorKind kind);  // "INVALID_ARGUMENT", "CANCELLED", "INTERNAL"

class JobError : public std::runtime_error {
 public:
  JobError(ErrorKind kind, const std::string& message, std::vector<FieldViolation> violations = {});
  // InvalidArgument with the violations; the message lists them ("frames must be ...; seed ...").
  explicit JobError(std::vector<FieldViolation> violations);
  ErrorKind kind() const { return kind_; }
  const std::vector<FieldViolation>& violations() const { return violations_; }

 private:
  ErrorKind kind_;
  std::vector<FieldViolation> violations_;
};

// "field description" (or the description alone for the request as a whole).
std::string violation_text(const FieldViolation& v);

}  // namespace hoidini::api
