#include "scene_request.h"

#include <algorithm>
#include <cmath>

#include "nn/check.h"
#include "quaternion.h"

namespace hoidini::api {

namespace {

using nlohmann::json;
constexpr double kDeg = M_PI / 180;

TableRequest parse_table(const json& t, FieldReader& r, const std::string& field) {
  TableRequest out;
  if (!r.object(t, field, {"center", "size", "height", "yaw_deg"})) return out;
  std::string f;
  if (const json* v = r.member(t, "center", field, f)) out.center = r.numbers<2>(*v, f);
  if (const json* v = r.member(t, "size", field, f)) out.size = r.numbers<2>(*v, f);
  if (const json* v = r.member(t, "height", field, f)) out.height = r.number(*v, f);
  if (const json* v = r.member(t, "yaw_deg", field, f)) out.yaw_deg = r.number(*v, f);
  return out;
}

ObjectPlacement parse_object(const json& o, FieldReader& r, const std::string& field) {
  ObjectPlacement out;
  if (!r.object(o, field, {"translation", "quaternion", "on_table", "yaw_deg"})) return out;
  std::string f;
  if (const json* v = r.member(o, "translation", field, f)) out.translation = r.numbers<3>(*v, f);
  if (const json* v = r.member(o, "quaternion", field, f)) out.quaternion = r.numbers<4>(*v, f);
  if (const json* v = r.member(o, "on_table", field, f)) out.on_table = r.numbers<2>(*v, f);
  if (const json* v = r.member(o, "yaw_deg", field, f)) out.yaw_deg = r.number(*v, f);
  return out;
}

StartPoseRequest parse_start(const json& s, FieldReader& r, const std::string& field) {
  StartPoseRequest out;
  if (!r.object(s, field, {"position", "yaw_deg"})) return out;
  std::string f;
  if (const json* v = r.member(s, "position", field, f)) out.position = r.numbers<2>(*v, f);
  if (const json* v = r.member(s, "yaw_deg", field, f)) out.yaw_deg = r.number(*v, f);
  return out;
}

}  // namespace

void SceneRequest::validate(const std::string& field, KeyStyle style, std::vector<FieldViolation>& out) const {
  const auto path = [&](const char* part, const char* key) {
    return field_path(field_path(field, part), key_name(key, style));
  };
  const auto side = [](double s) { return s >= 0.1 && s <= 5; };  // false for NaN
  if (table && table->size && !(side((*table->size)[0]) && side((*table->size)[1])))
    out.push_back({path("table", "size"), "must have each side in [0.1, 5] m"});
  const auto finite2 = [](const std::optional<std::array<double, 2>>& v) {
    return !v || (std::isfinite((*v)[0]) && std::isfinite((*v)[1]));
  };
  const auto finite1 = [](const std::optional<double>& v) { return !v || std::isfinite(*v); };
  if (table && !finite2(table->center)) out.push_back({path("table", "center"), "must be finite"});
  if (table && !finite1(table->height)) out.push_back({path("table", "height"), "must be finite"});
  if (table && !finite1(table->yaw_deg)) out.push_back({path("table", "yaw_deg"), "must be finite"});
  if (start && !finite2(start->position)) out.push_back({path("start", "position"), "must be finite"});
  if (start && !finite1(start->yaw_deg)) out.push_back({path("start", "yaw_deg"), "must be finite"});
  if (object) {
    const ObjectPlacement& o = *object;
    const std::string t = key_name("translation", style), q = key_name("quaternion", style),
                      on = key_name("on_table", style), yaw = key_name("yaw_deg", style);
    if (o.translation.has_value() == o.on_table.has_value())
      out.push_back({field_path(field, "object"),
                     "must give exactly one of '" + t + "' (with '" + q + "') and '" + on + "' (with '" + yaw + "')"});
    else if (o.translation && o.yaw_deg)
      out.push_back({path("object", "yaw_deg"), "goes with '" + on + "'; give '" + q + "' with '" + t + "'"});
    else if (o.on_table && o.quaternion)
      out.push_back({path("object", "quaternion"), "goes with '" + t + "'; give '" + yaw + "' with '" + on + "'"});
    const auto all_finite = [](const auto& v) {
      return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
    };
    if (o.quaternion && !(all_finite(*o.quaternion) && quaternion_norm(*o.quaternion) >= 1e-6))
      out.push_back({path("object", "quaternion"), "must be a finite non-zero quaternion"});
    const auto finite = [&](const char* key, const auto& v) {
      if (v && !all_finite(*v)) out.push_back({path("object", key), "must be finite"});
    };
    finite("translation", o.translation), finite("on_table", o.on_table);
    if (o.yaw_deg && !std::isfinite(*o.yaw_deg)) out.push_back({path("object", "yaw_deg"), "must be finite"});
  }
}

SceneRequest parse_scene(const json& j, FieldReader& r, const std::string& field) {
  SceneRequest s;
  if (!r.object(j, field, {"table", "object", "start"})) return s;
  std::string f;
  if (const json* v = r.member(j, "table", field, f)) s.table = parse_table(*v, r, f);
  if (const json* v = r.member(j, "object", field, f)) s.object = parse_object(*v, r, f);
  if (const json* v = r.member(j, "start", field, f)) s.start = parse_start(*v, r, f);
  return s;
}

json scene_request_json(const SceneRequest& s, KeyStyle style) {
  json j = json::object();
  const auto put = [&](json& o, const char* key, const auto& v) {
    if (v) o[key_name(key, style)] = json(*v);
  };
  if (s.table) {
    json t = json::object();
    put(t, "center", s.table->center), put(t, "size", s.table->size), put(t, "height", s.table->height);
    put(t, "yaw_deg", s.table->yaw_deg);
    j["table"] = t;
  }
  if (s.object) {
    json o = json::object();
    put(o, "translation", s.object->translation), put(o, "quaternion", s.object->quaternion);
    put(o, "on_table", s.object->on_table), put(o, "yaw_deg", s.object->yaw_deg);
    j["object"] = o;
  }
  if (s.start) {
    json o = json::object();
    put(o, "position", s.start->position), put(o, "yaw_deg", s.start->yaw_deg);
    j["start"] = o;
  }
  return j;
}

std::optional<diffusion::SceneSpec> resolve_scene(const SceneRequest& req, const geometry::Mesh& mesh,
                                                  std::optional<double> table_height, const std::string& field,
                                                  KeyStyle style, std::vector<FieldViolation>& out) {
  const size_t before = out.size();
  req.validate(field, style, out);
  if (out.size() > before) return std::nullopt;
  const auto path = [&](const char* part, const char* key) {
    return field_path(field_path(field, part), key_name(key, style));
  };
  // The canonical table (geometry::Table::canonical()) unless the request says otherwise.
  using geometry::Table;
  const TableRequest t = req.table.value_or(TableRequest{});
  const std::array<double, 2> centre = t.center.value_or(std::array{Table::kCanonicalCentre[0], Table::kCanonicalCentre[1]});
  const std::array<double, 2> size = t.size.value_or(std::array{Table::kCanonicalSizeX, Table::kCanonicalSizeY});
  const double height = table_height.value_or(t.height.value_or(Table::kCanonicalCentre[2]));
  if (!(height >= kMinTableHeight && height <= kMaxTableHeight)) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "must be in [%g, %g] m, got %g", kMinTableHeight, kMaxTableHeight, height);
    out.push_back({table_height ? key_name("table_height", style) : path("table", "height"), buf});
    return std::nullopt;
  }
  diffusion::SceneSpec s{Table::rectangle({centre[0], centre[1], height}, size[0], size[1], t.yaw_deg.value_or(0) * kDeg),
                         std::nullopt, {}};
  if (req.start) {
    if (req.start->position) s.start.x = (*req.start->position)[0], s.start.y = (*req.start->position)[1];
    s.start.yaw = req.start->yaw_deg.value_or(0) * kDeg;
  }
  if (s.table.inside_footprint({s.start.x, s.start.y, 0})) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "(%g, %g) is under the table", s.start.x, s.start.y);
    out.push_back({path("start", "position"), buf});
    return std::nullopt;
  }
  if (!req.object) {
    s.object = diffusion::default_object_pose(mesh, s.table, s.start);
  } else if (req.object->translation) {
    body::ObjectPose pose;
    const auto& p = *req.object->translation;
    pose.translation = {p[0], p[1], p[2]};
    if (req.object->quaternion) pose.rotation = xyzw_to_matrix(*req.object->quaternion);
    s.object = pose;
  } else {
    const auto& xy = *req.object->on_table;
    try {
      s.object = diffusion::object_on_table(mesh, s.table, xy[0], xy[1], req.object->yaw_deg.value_or(0) * kDeg);
    } catch (const Error& e) {
      out.push_back({path("object", "on_table"), e.what()});
      return std::nullopt;
    }
  }
  return s;
}

json resolved_scene_json(const diffusion::SceneSpec& s) {
  json corners = json::array();
  for (const auto& c : s.table.corners()) corners.push_back({c[0], c[1], c[2]});
  return {{"table", {{"corners", corners}}},
          {"object", {{"translation", s.object->translation}, {"quaternion", matrix_to_xyzw(s.object->rotation)}}},
          {"start", {{"position", {s.start.x, s.start.y}}, {"yaw_deg", s.start.yaw / kDeg}}}};
}

}  // namespace hoidini::api
