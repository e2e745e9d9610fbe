#include "json_fields.h"

#include <cctype>
#include <charconv>
#include <cmath>

namespace hoidini::api {

using nlohmann::json;

std::string key_name(std::string_view snake, KeyStyle style) {
  if (style == KeyStyle::Snake) return std::string(snake);
  std::string out;
  bool up = false;
  for (char c : snake) {
    if (c == '_') {
      up = true;
      continue;
    }
    out += up ? static_cast<char>(std::toupper(static_cast<unsigned char>(c))) : c;
    up = false;
  }
  return out;
}

std::string field_path(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string index_path(const std::string& parent, size_t i) { return parent + "[" + std::to_string(i) + "]"; }

bool FieldReader::object(const json& j, const std::string& field, std::initializer_list<std::string_view> allowed) {
  if (!j.is_object()) {
    add(field, "must be an object");
    return false;
  }
  for (const auto& [k, v] : j.items()) {
    bool ok = false;
    std::string list;
    for (std::string_view a : allowed) {
      const std::string name = key_name(a, style_);
      ok = ok || k == name;
      list += (list.empty() ? "" : ", ") + name;
    }
    if (!ok) add(field_path(field, k), "is not a known field (expected one of " + list + ")");
  }
  return true;
}

const json* FieldReader::member(const json& obj, std::string_view snake, const std::string& parent,
                                std::string& field) const {
  const std::string k = key_name(snake, style_);
  field = field_path(parent, k);
  if (!obj.is_object()) return nullptr;
  const auto it = obj.find(k);
  return it == obj.end() || it->is_null() ? nullptr : &*it;
}

std::optional<double> FieldReader::number(const json& j, const std::string& field) {
  if (!j.is_number() || !std::isfinite(j.get<double>())) {
    add(field, "must be a finite number");
    return std::nullopt;
  }
  return j.get<double>();
}

std::optional<int64_t> FieldReader::integer(const json& j, const std::string& field) {
  if (j.is_number_unsigned() && j.get<uint64_t>() > uint64_t(INT64_MAX)) {
    add(field, "is too large");
    return std::nullopt;
  }
  if (!j.is_number_integer()) {
    add(field, "must be an integer");
    return std::nullopt;
  }
  return j.get<int64_t>();
}

std::optional<uint64_t> FieldReader::uint64(const json& j, const std::string& field) {
  if (j.is_number_unsigned() || (j.is_number_integer() && j.get<int64_t>() >= 0)) return j.get<uint64_t>();
  if (j.is_string()) {
    const std::string& s = j.get_ref<const std::string&>();
    uint64_t v = 0;
    const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (!s.empty() && ec == std::errc() && end == s.data() + s.size()) return v;
  }
  add(field, "must be a non-negative integer below 2^64 (a number or a decimal string)");
  return std::nullopt;
}

std::optional<std::string> FieldReader::string(const json& j, const std::string& field) {
  if (!j.is_string()) {
    add(field, "must be a string");
    return std::nullopt;
  }
  return j.get<std::string>();
}

std::optional<bool> FieldReader::boolean(const json& j, const std::string& field) {
  if (!j.is_boolean()) {
    add(field, "must be true or false");
    return std::nullopt;
  }
  return j.get<bool>();
}

bool valid_utf8(std::string_view s) {
  size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    int n = 0;
    uint32_t cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      n = 1, cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      n = 2, cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      n = 3, cp = c & 0x07;
    } else {
      return false;
    }
    for (int k = 1; k <= n; ++k) {
      if (i + k >= s.size()) return false;
      const auto d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xC0) != 0x80) return false;
      cp = (cp << 6) | (d & 0x3F);
    }
    // Overlong forms, surrogates and values past U+10FFFF are not UTF-8.
    static constexpr uint32_t kMin[4] = {0, 0x80, 0x800, 0x10000};
    if (cp < kMin[n] || (cp >= 0xD800 && cp <= 0xDFFF) || cp > 0x10FFFF) return false;
    i += n + 1;
  }
  return true;
}

}  // namespace hoidini::api
