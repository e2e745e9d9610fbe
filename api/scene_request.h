// The scene a request asks for, as values: the table, the object's pose and the body's start pose,
// each value optional (unset: the canonical scene's, DESIGN.md 4). Its JSON is the scene file of
// docs/file-formats.md (snake_case keys) or the service request's "scene" (the same in lowerCamelCase).
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "diffusion/start_state.h"
#include "errors.h"
#include "geometry/mesh.h"
#include "json_fields.h"

namespace hoidini::api {

struct TableRequest {
  std::optional<std::array<double, 2>> center{}, size{};  // m; each side in [0.1, 5]
  std::optional<double> height{}, yaw_deg{};
};
// Exactly one of: a pose (translation, optionally with a rotation), or a spot on the table top
// (on_table x, y, optionally turned by yaw_deg about z).
struct ObjectPlacement {
  std::optional<std::array<double, 3>> translation{};
  std::optional<std::array<double, 4>> quaternion{};  // (x, y, z, w), with translation
  std::optional<std::array<double, 2>> on_table{};
  std::optional<double> yaw_deg{};                    // with on_table
};
struct StartPoseRequest {
  std::optional<std::array<double, 2>> position{};  // the pelvis above (x, y)
  std::optional<double> yaw_deg{};                  // 0 faces +y
};

struct SceneRequest {
  std::optional<TableRequest> table;
  std::optional<ObjectPlacement> object;
  std::optional<StartPoseRequest> start;
  bool empty() const { return !table && !object && !start; }
  // The checks that need no mesh (sizes, one placement, non-zero quaternion), named under `field`.
  void validate(const std::string& field, KeyStyle style, std::vector<FieldViolation>& out) const;
};

// Table heights a request may ask for (m).
inline constexpr double kMinTableHeight = 0.3, kMaxTableHeight = 1.5;

// Reads a scene object; every problem is a violation named under `field` ("scene" -> "scene.table.size").
SceneRequest parse_scene(const nlohmann::json& j, FieldReader& reader, const std::string& field);
// The values that are set, in the style's keys.
nlohmann::json scene_request_json(const SceneRequest& scene, KeyStyle style);

// The scene resolved against the object mesh: table (table_height, when set, replaces its height;
// the result must lie in [kMinTableHeight, kMaxTableHeight]), object pose (default: in front of the
// right hand) and start pose. A start under the table or an object spot off the table is a
// violation (named under `field`, or "tableHeight" for the height); returns nullopt after one.
std::optional<diffusion::SceneSpec> resolve_scene(const SceneRequest& scene, const geometry::Mesh& object,
                                                  std::optional<double> table_height, const std::string& field,
                                                  KeyStyle style, std::vector<FieldViolation>& out);

// A resolved scene as the provenance records it: table corners, object translation + quaternion,
// start position + yaw_deg.
nlohmann::json resolved_scene_json(const diffusion::SceneSpec& scene);

}  // namespace hoidini::api
