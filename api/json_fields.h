// Typed reads of request JSON that never throw: every missing, unknown or mistyped value adds a
// FieldViolation named by its path ("scene.table.size", "goals[2].frame") and reads as unset. JSON
// null reads as unset too (proto3 JSON: null is the default). Keys are given in snake_case and
// spelled in the reader's style: the service's lowerCamelCase ("yaw_deg" -> "yawDeg") or the scene
// file's snake_case.
#pragma once

#include <array>
#include <cstdint>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "errors.h"

namespace hoidini::api {

enum class KeyStyle { Camel, Snake };
// A snake_case key in the style's spelling.
std::string key_name(std::string_view snake, KeyStyle style);
// "parent.key" ("key" when parent is empty) and "parent[i]".
std::string field_path(const std::string& parent, const std::string& key);
std::string index_path(const std::string& parent, size_t i);

class FieldReader {
 public:
  explicit FieldReader(std::vector<FieldViolation>& out, KeyStyle style = KeyStyle::Camel)
      : out_(out), style_(style) {}
  KeyStyle style() const { return style_; }
  void add(const std::string& field, const std::string& description) { out_.push_back({field, description}); }

  // j must be an object whose keys are among `allowed` (snake_case); false (with a violation) if
  // it is not an object; an unknown key is a violation of its own.
  bool object(const nlohmann::json& j, const std::string& field, std::initializer_list<std::string_view> allowed);
  // The member `snake` of an object that has it and is not null, else null; `field` gets its path.
  const nlohmann::json* member(const nlohmann::json& obj, std::string_view snake, const std::string& parent,
                               std::string& field) const;

  std::optional<double> number(const nlohmann::json& j, const std::string& field);  // finite
  std::optional<int64_t> integer(const nlohmann::json& j, const std::string& field);
  // A non-negative integer, as a JSON number or a decimal string (proto3 JSON's 64-bit form).
  std::optional<uint64_t> uint64(const nlohmann::json& j, const std::string& field);
  std::optional<std::string> string(const nlohmann::json& j, const std::string& field);
  std::optional<bool> boolean(const nlohmann::json& j, const std::string& field);
  template <size_t N>
  std::optional<std::array<double, N>> numbers(const nlohmann::json& j, const std::string& field) {
    if (!j.is_array() || j.size() != N) {
      add(field, "must be an array of " + std::to_string(N) + " numbers");
      return std::nullopt;
    }
    std::array<double, N> out{};
    for (size_t i = 0; i < N; ++i) {
      const std::optional<double> v = number(j[i], index_path(field, i));
      if (!v) return std::nullopt;
      out[i] = *v;
    }
    return out;
  }

 private:
  std::vector<FieldViolation>& out_;
  KeyStyle style_;
};

// Whether a string is well-formed UTF-8 (what JSON output requires).
bool valid_utf8(std::string_view s);

}  // namespace hoidini::api
