#include "generation_request.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "base64.h"
#include "hash.h"
#include "nn/check.h"
#include "quaternion.h"

namespace hoidini::api {

namespace {

using nlohmann::json;
using detail::concat;

bool finite(const auto& values) {
  return std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); });
}

// Adds "must be in [lo, hi], got v" unless lo <= v <= hi.
template <class T>
void check_range(std::vector<FieldViolation>& out, const std::string& field, T v, T lo, T hi, const char* unit = "") {
  if (!(v >= lo && v <= hi)) out.push_back({field, concat("must be in [", lo, ", ", hi, "]", unit, ", got ", v)});
}

void validate_dno(const DnoRequest& d, const RequestLimits& limits, std::vector<FieldViolation>& out) {
  if (d.steps)
    for (size_t i = 0; i < 2; ++i) check_range(out, index_path("dno.steps", i), (*d.steps)[i], int64_t{1}, limits.max_dno_steps);
  if (d.lr)
    for (size_t i = 0; i < 2; ++i) {
      const double x = (*d.lr)[i];
      if (!(std::isfinite(x) && x > 0 && x <= 10)) out.push_back({index_path("dno.lr", i), concat("must be in (0, 10], got ", x)});
    }
  check_range(out, "dno.cgScale", d.cg_scale, 0.0, 100.0);
  if (d.contact_refit) check_range(out, "dno.contactRefit", *d.contact_refit, int64_t{0}, limits.max_dno_steps);
  if (d.grasp_refine) check_range(out, "dno.graspRefine", *d.grasp_refine, int64_t{0}, limits.max_dno_steps);
  if (d.contact_candidates) check_range(out, "dno.contactCandidates", *d.contact_candidates, int64_t{1}, int64_t{64});
}

void validate_goals(const GenerationRequest& r, std::vector<FieldViolation>& out) {
  for (size_t i = 0; i < r.goals.size(); ++i) {
    const GoalRequest& g = r.goals[i];
    const std::string f = index_path("goals", i);
    if (g.frame < 0 || g.frame >= r.frames)
      out.push_back({f + ".frame", concat("is outside the output's frames [0, ", r.frames, "), got ", g.frame)});
    if (!finite(g.translation)) out.push_back({f + ".translation", "must be finite"});
    if (g.quaternion && !(finite(*g.quaternion) && quaternion_norm(*g.quaternion) >= 1e-6))
      out.push_back({f + ".quaternion", "must be a finite non-zero quaternion (the zero quaternion is no rotation)"});
  }
}

json mesh_json(const MeshObject& m) {
  json j = {{"name", m.name},
            {"format", m.loaded.format},
            {"units", geometry::units_name(m.loaded.units)},
            {"scale", m.loaded.scale},
            {"fnv1a64", m.fnv1a64}};
  if (!m.loaded.units_note.empty()) j["unitsNote"] = m.loaded.units_note;
  return j;
}

json optional_json(const auto& v) { return v ? json(*v) : json(nullptr); }

// Whether `field` is `outer` or lies inside it ("goals[1].frame" in "goals[1]", not "goals[10]").
bool within(const std::string& field, const std::string& outer) {
  if (field.rfind(outer, 0) != 0) return false;
  return outer.empty() || field.size() == outer.size() || field[outer.size()] == '.' || field[outer.size()] == '[';
}

// A name for JSON and glTF: its bytes, or '?' for each one that is not part of valid UTF-8.
std::string utf8_or_replaced(const std::string& s) {
  if (valid_utf8(s)) return s;
  std::string out;
  for (char c : s) out += static_cast<unsigned char>(c) < 0x80 ? c : '?';
  return out;
}

// ---- reading the service's JSON ----

ObjectRequest parse_object(const json& j, FieldReader& r, const MeshResolver& resolve, const JsonRequestLimits& limits) {
  ObjectRequest o;
  if (!r.object(j, "object", {"library", "mesh_id", "mesh"})) return o;
  const auto set = [&](const char* k) { return j.contains(k) && !j[k].is_null(); };  // null is unset
  if (set("library") + set("meshId") + set("mesh") != 1) {
    r.add("object", "must have exactly one of library, meshId and mesh");
    return o;
  }
  std::string f;
  if (const json* v = r.member(j, "library", "object", f)) {
    if (const auto name = r.string(*v, f)) o.library = *name;
  } else if (const json* v = r.member(j, "mesh_id", "object", f)) {
    const auto id = r.string(*v, f);
    if (!id) return o;
    o.mesh = resolve ? resolve(*id) : nullptr;
    if (!o.mesh) r.add(f, "names no stored mesh ('" + *id + "')");
  } else if (const json* v = r.member(j, "mesh", "object", f)) {
    if (!r.object(*v, f, {"format", "data", "units"})) return o;
    std::string ff, fd, fu;
    const json* format = r.member(*v, "format", f, ff);
    const json* data = r.member(*v, "data", f, fd);
    const json* units = r.member(*v, "units", f, fu);
    if (!format) r.add(ff, "is required");
    if (!data) r.add(fd, "is required");
    const auto fmt = format ? r.string(*format, ff) : std::nullopt;
    const auto text = data ? r.string(*data, fd) : std::nullopt;
    geometry::MeshLoadOptions options;
    if (units) {
      const auto u = r.string(*units, fu);
      const auto parsed = u ? parse_units(*u) : std::nullopt;
      if (u && !parsed) r.add(fu, "must be one of auto, metres, centimetres, millimetres, got '" + *u + "'");
      if (!parsed) return o;
      options.units = *parsed;
    }
    const std::vector<std::string>& formats = geometry::mesh_formats();
    if (fmt && std::find(formats.begin(), formats.end(), *fmt) == formats.end()) {
      std::string list;
      for (const std::string& x : formats) list += (list.empty() ? "" : ", ") + x;
      r.add(ff, "must be one of " + list + ", got '" + *fmt + "'");
      return o;
    }
    if (!fmt || !text) return o;
    if (static_cast<int64_t>(text->size()) / 4 * 3 > limits.max_mesh_bytes) {
      r.add(fd, concat("is larger than the limit of ", limits.max_mesh_bytes, " bytes"));
      return o;
    }
    const std::optional<std::string> bytes = base64_decode(*text);
    if (!bytes) {
      r.add(fd, "is not valid base64");
      return o;
    }
    const std::string name = "mesh-" + hex64(fnv1a64(*bytes)).substr(0, 12) + "." + *fmt;
    try {
      o.mesh = mesh_object_from_memory(*bytes, *fmt, name, options);
    } catch (const std::exception& e) {  // Error, or an allocation a crafted file asked for
      r.add(fd, concat("is not a usable mesh: ", e.what()));
    }
  }
  return o;
}

std::vector<GoalRequest> parse_goals(const json& j, FieldReader& r) {
  std::vector<GoalRequest> goals;
  if (!j.is_array()) {
    r.add("goals", "must be an array");
    return goals;
  }
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string field = index_path("goals", i);
    GoalRequest g;
    if (!r.object(j[i], field, {"frame", "translation", "quaternion"})) continue;
    std::string f;
    if (const json* v = r.member(j[i], "frame", field, f)) {
      if (const auto n = r.integer(*v, f)) g.frame = *n;
    } else {
      r.add(f, "is required");
    }
    if (const json* v = r.member(j[i], "translation", field, f)) {
      if (const auto t = r.numbers<3>(*v, f)) g.translation = *t;
    } else {
      r.add(f, "is required");
    }
    if (const json* v = r.member(j[i], "quaternion", field, f)) g.quaternion = r.numbers<4>(*v, f);
    goals.push_back(g);
  }
  return goals;
}

DnoRequest parse_dno(const json& j, FieldReader& r) {
  DnoRequest d;
  if (!r.object(j, "dno", {"steps", "lr", "cg_scale", "contact_refit", "grasp_refine", "contact_candidates",
                           "object_rest"})) return d;
  std::string f;
  if (const json* v = r.member(j, "steps", "dno", f)) {
    if (!v->is_array() || v->size() != 2) {
      r.add(f, "must be an array of 2 integers (phase 1, phase 2)");
    } else {
      const auto a = r.integer((*v)[0], index_path(f, 0)), b = r.integer((*v)[1], index_path(f, 1));
      if (a && b) d.steps = std::array<int64_t, 2>{*a, *b};
    }
  }
  if (const json* v = r.member(j, "lr", "dno", f)) d.lr = r.numbers<2>(*v, f);
  if (const json* v = r.member(j, "cg_scale", "dno", f))
    if (const auto x = r.number(*v, f)) d.cg_scale = *x;
  if (const json* v = r.member(j, "contact_refit", "dno", f)) d.contact_refit = r.integer(*v, f);
  if (const json* v = r.member(j, "grasp_refine", "dno", f)) d.grasp_refine = r.integer(*v, f);
  if (const json* v = r.member(j, "contact_candidates", "dno", f)) d.contact_candidates = r.integer(*v, f);
  if (const json* v = r.member(j, "object_rest", "dno", f)) d.object_rest = r.boolean(*v, f);
  return d;
}

}  // namespace

std::shared_ptr<const MeshObject> load_mesh_object(const std::string& path, const geometry::MeshLoadOptions& options) {
  auto m = std::make_shared<MeshObject>();
  m->name = utf8_or_replaced(std::filesystem::path(path).filename().string());
  m->loaded = geometry::load_mesh(path, options);
  m->fnv1a64 = hex64(fnv1a64_file(path));
  return m;
}

std::shared_ptr<const MeshObject> mesh_object_from_memory(const std::string& bytes, const std::string& format,
                                                          const std::string& name,
                                                          const geometry::MeshLoadOptions& options,
                                                          const std::map<std::string, std::string>& companions) {
  auto m = std::make_shared<MeshObject>();
  m->name = utf8_or_replaced(name);
  m->loaded = geometry::load_mesh_from_memory(bytes.data(), bytes.size(), format, options, companions);
  uint64_t h = fnv1a64(bytes);
  for (const auto& [file, content] : companions) h = fnv1a64(content, fnv1a64(file, h));
  m->fnv1a64 = hex64(h);
  return m;
}

std::string mode_choice(const std::string& name) {
  return "must be one of " + dno::mode_names() + ", got '" + name + "'";
}

std::optional<geometry::Units> parse_units(const std::string& name) {
  for (geometry::Units u : {geometry::Units::Auto, geometry::Units::Metres, geometry::Units::Centimetres,
                            geometry::Units::Millimetres})
    if (name == geometry::units_name(u)) return u;
  return std::nullopt;
}

json DnoRequest::to_json() const {
  return {{"steps", optional_json(steps)},
          {"lr", optional_json(lr)},
          {"cgScale", cg_scale},
          {"contactRefit", optional_json(contact_refit)},
          {"graspRefine", optional_json(grasp_refine)},
          {"contactCandidates", optional_json(contact_candidates)},
          {"objectRest", optional_json(object_rest)}};
}

std::vector<FieldViolation> GenerationRequest::validate(const RequestLimits& limits) const {
  std::vector<FieldViolation> out;
  if (prompt.empty()) out.push_back({"prompt", "is required"});
  if (static_cast<int64_t>(prompt.size()) > limits.max_prompt_bytes)
    out.push_back({"prompt", concat("is longer than ", limits.max_prompt_bytes, " bytes (", prompt.size(), ")")});
  if (!valid_utf8(prompt)) out.push_back({"prompt", "is not valid UTF-8"});
  if (object.library.empty() == !object.mesh) out.push_back({"object", "must name exactly one of a library object and a mesh"});
  if (object.mesh && object.mesh->loaded.mesh.num_faces() == 0) out.push_back({"object.mesh", "has no faces"});
  check_range(out, "frames", frames, int64_t{1}, limits.max_frames);
  check_range(out, "samples", samples, int64_t{1}, limits.max_samples);
  if (!(std::isfinite(guidance) && guidance >= 0 && guidance <= 20))
    out.push_back({"guidance", concat("must be in [0, 20], got ", guidance)});
  if (table_height) check_range(out, "tableHeight", *table_height, kMinTableHeight, kMaxTableHeight, " m");
  scene.validate("scene", KeyStyle::Camel, out);
  if (start.sequence && !scene.empty()) out.push_back({"scene", "must be empty when the start is a sequence's (it brings its own scene)"});
  if (start.sequence && table_height) out.push_back({"tableHeight", "must be unset when the start is a sequence's (it brings its own table)"});
  if (start.first_frame < 0) out.push_back({"start.firstFrame", concat("must be >= 0, got ", start.first_frame)});
  validate_goals(*this, out);
  validate_dno(dno, limits, out);
  check_range(out, "threads", threads, 0, limits.max_threads);
  return out;
}

json GenerationRequest::to_json() const {
  json goals_json = json::array();
  for (const GoalRequest& g : goals)
    goals_json.push_back({{"frame", g.frame}, {"translation", g.translation}, {"quaternion", optional_json(g.quaternion)}});
  json j = {{"prompt", prompt},
          {"object", object.mesh ? json{{"mesh", mesh_json(*object.mesh)}} : json{{"library", object.library}}},
          {"scene", scene.empty() ? json(nullptr) : scene_request_json(scene, KeyStyle::Camel)},
          {"tableHeight", optional_json(table_height)},
          {"goals", goals_json},
          {"frames", frames},
          {"samples", samples},
          {"seed", seed ? json(std::to_string(*seed)) : json(nullptr)},
          {"mode", dno::mode_name(mode)},
          {"guidance", guidance},
          {"dno", dno.to_json()},
          {"keepPhases", keep_phases}};
  if (start.sequence) j["start"] = {{"sequence", start.sequence->id}, {"firstFrame", start.first_frame}};
  return j;
}

GenerationRequest request_from_json(const json& body, std::vector<FieldViolation>& violations, const MeshResolver& resolve,
                                    const JsonRequestLimits& limits) {
  GenerationRequest req;
  FieldReader r(violations);
  if (!r.object(body, "", {"prompt", "object", "scene", "table_height", "goals", "frames", "samples", "seed", "mode",
                           "guidance", "dno", "keep_phases"}))
    return req;
  std::string f;
  if (const json* v = r.member(body, "prompt", "", f)) {
    if (const auto s = r.string(*v, f)) req.prompt = *s;
  }
  if (const json* v = r.member(body, "object", "", f))
    req.object = parse_object(*v, r, resolve, limits);
  else
    r.add(f, "is required");
  if (const json* v = r.member(body, "scene", "", f)) req.scene = parse_scene(*v, r, f);
  if (const json* v = r.member(body, "table_height", "", f)) req.table_height = r.number(*v, f);
  if (const json* v = r.member(body, "goals", "", f)) req.goals = parse_goals(*v, r);
  if (const json* v = r.member(body, "frames", "", f))
    if (const auto n = r.integer(*v, f)) req.frames = *n;
  if (const json* v = r.member(body, "samples", "", f))
    if (const auto n = r.integer(*v, f)) req.samples = *n;
  if (const json* v = r.member(body, "seed", "", f)) req.seed = r.uint64(*v, f);
  if (const json* v = r.member(body, "mode", "", f)) {
    if (const auto name = r.string(*v, f)) {
      const std::optional<dno::Mode> m = dno::find_mode(*name);
      if (m) req.mode = *m;
      if (!m) r.add(f, mode_choice(*name));
    }
  }
  if (const json* v = r.member(body, "guidance", "", f))
    if (const auto x = r.number(*v, f)) req.guidance = *x;
  if (const json* v = r.member(body, "dno", "", f)) req.dno = parse_dno(*v, r);
  if (const json* v = r.member(body, "keep_phases", "", f))
    if (const auto b = r.boolean(*v, f)) req.keep_phases = *b;
  // The values' own rules, but for the fields already found wrong (a field, or one inside it).
  const size_t shape_errors = violations.size();
  for (FieldViolation& v : req.validate(limits)) {
    bool known = false;
    for (size_t i = 0; i < shape_errors; ++i)
      known = known || within(v.field, violations[i].field) || within(violations[i].field, v.field);
    if (!known) violations.push_back(std::move(v));
  }
  return req;
}

}  // namespace hoidini::api
