#include "demo_animation.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "animation_json.h"
#include "body/builtin_body.h"
#include "body/skeleton.h"
#include "geometry/mesh_io.h"
#include "geometry/table.h"
#include "glb_writer.h"
#include "nn/atomic_file.h"
#include "object_library.h"

namespace hoidini::api {

namespace {

using body::Vec3;
using nlohmann::json;

double distance(const Vec3& a, const Vec3& b) {
  return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}
double mm(double metres) {
  return std::round(metres * 1e4) / 10;
}  // to 0.1 mm

// Fails early, before minutes of work, when a file could not be written where asked.
void check_writable(const std::string& path, const char* what) {
  HOI_CHECK(!path.empty(), what, " path is empty");
  const std::filesystem::path p(path);
  HOI_CHECK(!std::filesystem::is_directory(p), path, ": is a directory");
  const std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : std::filesystem::path(".");
  HOI_CHECK(std::filesystem::is_directory(dir), path, ": cannot write (no directory ", dir.string(), ")");
  HOI_CHECK(access(dir.c_str(), W_OK) == 0, path, ": cannot write (directory not writable)");
}

void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  nn::write_file_atomically(path, [&](std::ostream& o) {
    o.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
  });
}

}  // namespace

Animation demo_to_animation(const body::BodyModel& body, const data::DemoMotion& motion,
                            const std::string& object_name) {
  Animation a;
  a.fps = motion.fps;
  a.frames = motion.frames();
  const int64_t F = a.frames, J = body::kJoints;
  a.root_translation.resize(F * 3);
  a.local_rotations.resize(F * J * 9);
  a.joint_positions.resize(F * J * 3);
  a.object_translation.resize(F * 3);
  a.object_rotation.resize(F * 9);
  for (int64_t f = 0; f < F; ++f) {
    const body::Pose& p = motion.poses[f];
    const body::WorldPose w = body::world_pose(body, p);
    std::copy(p.root.begin(), p.root.end(), a.root_translation.begin() + f * 3);
    std::copy(p.local.begin(), p.local.end(), a.local_rotations.begin() + f * J * 9);
    std::copy(w.joints.begin(), w.joints.end(), a.joint_positions.begin() + f * J * 3);
    const body::ObjectPose& o = motion.object[f];
    std::copy(o.translation.begin(), o.translation.end(), a.object_translation.begin() + f * 3);
    std::copy(o.rotation.begin(), o.rotation.end(), a.object_rotation.begin() + f * 9);
  }
  a.object_name = object_name;
  a.contact = motion.contact;
  a.contact_points = motion.contact_points;
  a.anchor_vertices.assign(body.anchors.begin(), body.anchors.end());
  return a;
}

json demo_metrics(const body::BodyModel& body, const data::DemoMotion& motion, const geometry::Table& table) {
  const int64_t F = motion.frames();
  const Vec3& start = motion.object.front().translation;
  double lift = 0, drift = 0, in_table = 0;
  const body::WorldPose first = body::world_pose(body, motion.poses.front());
  const body::SkinSet all(body);
  for (int64_t f = 0; f < F; ++f) {
    lift = std::max(lift, motion.object[f].translation[2] - start[2]);
    const body::WorldPose w = body::world_pose(body, motion.poses[f]);
    for (int j : {7, 8, body::kLeftFoot, body::kRightFoot})
      drift = std::max(drift, distance(w.joint(j), first.joint(j)));
    // Depth of the body in the table top (the exported mesh's 3 cm slab).
    for (const Vec3& v : body::skin_vertices(all, w))
      if (table.inside_footprint(v) && table.signed_height(v) < 0 && table.signed_height(v) > -0.03)
        in_table = std::max(in_table, -table.signed_height(v));
  }
  const body::GraspResult& g = motion.grasp;
  double contact = 0;
  for (double d : g.contacts.distances) contact = std::max(contact, std::abs(d));
  json touching = json::array();
  for (int k = 0; k < body::kFingers; ++k)
    if (g.touching[k]) touching.push_back(body::finger_name(k));
  return {{"lift_mm", mm(lift)},
          {"object_return_mm", mm(distance(motion.object.back().translation, start))},
          {"grasp", motion.top_grasp ? "top" : "side"},
          {"fingers_touching", touching},
          {"contact_anchors", g.contacts.anchors.size()},
          {"contact_distance_max_mm", mm(contact)},
          {"penetration_mm", mm(g.penetration)},
          {"table_penetration_mm", mm(in_table)},
          {"foot_drift_mm", mm(drift)},
          {"reach_error_mm", mm(motion.reach_error)},
          {"held_frames", {motion.first_held, motion.last_held}}};
}

json run_demo_animation(const DemoRequest& request, const body::BodyModel& body, const ObjectLibrary& objects) {
  check_writable(request.glb_path, "--out");
  if (!request.json_path.empty()) check_writable(request.json_path, "--json");
  HOI_CHECK(request.json_path.empty() ||
                std::filesystem::absolute(request.json_path) != std::filesystem::absolute(request.glb_path),
            "--json and --out name the same file");
  const geometry::Mesh& mesh = objects.mesh(request.object);
  const geometry::Table table = geometry::Table::canonical();
  const data::DemoMotion motion = data::make_demo_motion(body, mesh, table, request.options);
  const Animation anim = demo_to_animation(body, motion, request.object);
  const json metrics = demo_metrics(body, motion, table);
  const std::vector<uint8_t> glb = encode_glb(body, anim, &mesh, {StaticMesh{"table", table.mesh()}});
  const json provenance = {{"command", "demo-animation"},
                           {"object", request.object},
                           {"hand", body::side_name(request.options.side)},
                           {"frames", request.options.frames},
                           {"fps", request.options.fps},
                           {"lift_m", request.options.lift}};
  const json j = request.json_path.empty() ? json() : animation_to_json(anim, "builtin", metrics, provenance);
  write_bytes(request.glb_path, glb);
  if (!request.json_path.empty()) {
    try {
      write_animation_json(request.json_path, j);
    } catch (...) {
      std::filesystem::remove(request.glb_path);  // both files or neither
      throw;
    }
  }
  return metrics;
}

}  // namespace hoidini::api
