// Standard base64 (RFC 4648 section 4, '=' padding) for the meshes a service request carries inline.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace hoidini::api {

std::string base64_encode(std::string_view bytes);
// nullopt unless `text` is padded standard base64 (no white space, no other characters).
std::optional<std::string> base64_decode(std::string_view text);

}  // namespace hoidini::api
