// The animation JSON (schema: docs/animation-json.md): per-field arrays over frames in the
// conventions of DESIGN.md 4, meshes by reference, plus the caller's metrics and provenance.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "animation.h"

namespace hoidini::api {

inline constexpr const char* kAnimationFormat = "hoidini-animation";
inline constexpr int kAnimationFormatVersion = 1;

// `body_model` names the body (e.g. "builtin"); metrics and provenance are copied in as given.
nlohmann::json animation_to_json(const Animation& anim, const std::string& body_model,
                                 const nlohmann::json& metrics = nlohmann::json::object(),
                                 const nlohmann::json& provenance = nlohmann::json::object());
// Compact JSON, written atomically.
void write_animation_json(const std::string& path, const nlohmann::json& j);

}  // namespace hoidini::api
