#include "animation_json.h"

#include <cmath>

#include "body/rotations.h"
#include "body/skeleton.h"
#include "nn/atomic_file.h"

namespace hoidini::api {

namespace {

using nlohmann::json;

// Values rounded to 1e-6 (a micrometre, or 1e-6 of a unit quaternion) print short and stay exact
// enough for every use; the same input always prints the same bytes.
double round6(double x) {
  return std::round(x * 1e6) / 1e6;
}

// [n, width] floats -> [[...], ...] (grouped by `group` rows when group > 1: [frames][group][width]).
json rows(const float* v, int64_t n, int width, int64_t group = 1) {
  json out = json::array();
  for (int64_t i = 0; i < n; i += group) {
    json g = json::array();
    for (int64_t k = i; k < i + group; ++k) {
      json r = json::array();
      for (int c = 0; c < width; ++c) r.push_back(round6(v[k * width + c]));
      g.push_back(std::move(r));
    }
    out.push_back(group == 1 ? g[0] : g);
  }
  return out;
}

// Rotation matrices [n, 9] -> quaternions (x, y, z, w) and axis-angle [n, 3].
void rotations(const std::vector<float>& r, int64_t n, std::vector<float>& xyzw, std::vector<float>& aa) {
  std::vector<float> wxyz(n * 4);
  body::matrix_to_quaternion<float>(nn::View<float>(wxyz.data(), {n, 4}),
                                    nn::CView<float>(r.data(), {n, 3, 3}));
  aa.resize(n * 3);
  body::quaternion_to_axis_angle<float>(nn::View<float>(aa.data(), {n, 3}),
                                        nn::CView<float>(wxyz.data(), {n, 4}));
  xyzw.resize(n * 4);
  for (int64_t k = 0; k < n; ++k) {
    const float* q = wxyz.data() + 4 * k;
    float* o = xyzw.data() + 4 * k;
    o[0] = q[1], o[1] = q[2], o[2] = q[3], o[3] = q[0];
  }
}

}  // namespace

json animation_to_json(const Animation& anim, const std::string& body_model, const json& metrics,
                       const json& provenance) {
  anim.validate();
  const int64_t F = anim.frames, J = body::kJoints;
  json j;
  j["format"] = kAnimationFormat;
  j["version"] = kAnimationFormatVersion;
  j["fps"] = anim.fps;
  j["frames"] = F;
  j["coordinates"] = {{"units", "m"},
                      {"up", "+z"},
                      {"body_forward", "+y"},
                      {"rotations", "column vectors (v_world = R v + t); quaternions (x, y, z, w)"}};
  std::vector<std::string> names(body::kJointNames.begin(), body::kJointNames.end());
  j["body"] = {{"model", body_model},
               {"joints", names},
               {"parents", std::vector<int>(body::kParents.begin(), body::kParents.end())}};
  j["root_translation"] = rows(anim.root_translation.data(), F, 3);
  std::vector<float> q, aa;
  rotations(anim.local_rotations, F * J, q, aa);
  j["joint_rotations"] = {{"quaternion", rows(q.data(), F * J, 4, J)},
                          {"axis_angle", rows(aa.data(), F * J, 3, J)}};
  j["joint_positions"] = rows(anim.joint_positions.data(), F * J, 3, J);
  if (anim.has_object()) {
    rotations(anim.object_rotation, F, q, aa);
    j["object"] = {{"mesh", anim.object_name},
                   {"mesh_units", anim.object_units},
                   {"mesh_scale", anim.object_scale},
                   {"translation", rows(anim.object_translation.data(), F, 3)},
                   {"quaternion", rows(q.data(), F, 4)},
                   {"axis_angle", rows(aa.data(), F, 3)}};
  } else {
    j["object"] = nullptr;
  }
  if (anim.has_contacts()) {
    json on = json::array();
    for (int64_t f = 0; f < F; ++f)
      on.push_back(std::vector<int>(anim.contact.begin() + f * body::kAnchors,
                                    anim.contact.begin() + (f + 1) * body::kAnchors));
    j["contacts"] = {
        {"anchors", body::kAnchors},
        {"on", on},
        {"object_points", rows(anim.contact_points.data(), F * body::kAnchors, 3, body::kAnchors)}};
    if (!anim.anchor_vertices.empty()) j["contacts"]["anchor_vertices"] = anim.anchor_vertices;
  } else {
    j["contacts"] = nullptr;
  }
  j["metrics"] = metrics;
  j["provenance"] = provenance;
  return j;
}

void write_animation_json(const std::string& path, const json& j) {
  const std::string text = j.dump();
  nn::write_file_atomically(path, [&](std::ostream& out) { out << text << '\n'; });
}

}  // namespace hoidini::api
