#include "eval/plausibility.h"

#include <algorithm>
#include <cmath>

#include "body/skeleton.h"
#include "geometry/topology.h"

namespace hoidini::eval {

namespace {

using V3 = std::array<double, 3>;
constexpr double kDeg = 180 / M_PI;

V3 point(const float* p) { return {p[0], p[1], p[2]}; }
V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double angle_deg(const V3& a, const V3& b) {
  const double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const double n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]) * std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
  return n > 0 ? std::acos(std::clamp(d / n, -1.0, 1.0)) * kDeg : 0;
}

// The largest glide of a planted stretch and the steps of one foot (ankle joint j).
void foot(const MotionView& m, int j, const PlausibilityLimits& lim, Plausibility& out) {
  double lowest = 1e9;
  for (int64_t f = 0; f < m.frames; ++f) lowest = std::min(lowest, double(m.joint(f, j)[2]));
  bool planted = false, had = false;
  double start_x = 0, start_y = 0, end_x = 0, end_y = 0;
  for (int64_t f = 0; f < m.frames; ++f) {
    const float* a = m.joint(f, j);
    const bool now = a[2] - lowest < lim.plant_height;
    if (now && !planted) {  // a new stretch: a step when it lands away from where the last one ended
      if (had && std::hypot(a[0] - end_x, a[1] - end_y) >= lim.step_distance) ++out.steps;
      start_x = a[0], start_y = a[1];
      had = true;
    }
    if (now) {
      // The glide is how far the planted ankle gets from where the stretch began (its path length
      // would count the model's frame-to-frame jitter, centimetres over a few seconds, as sliding).
      out.max_foot_glide_cm = std::max(out.max_foot_glide_cm, 100 * std::hypot(a[0] - start_x, a[1] - start_y));
      end_x = a[0], end_y = a[1];
    }
    planted = now;
  }
}

// Whether a vertex belongs to the torso, legs or arms: its strongest joint is neither the head nor
// the neck nor a wrist or finger joint.
std::vector<int64_t> trunk_and_limbs(const body::BodyModel& b) {
  std::vector<int64_t> ids;
  for (int64_t v = 0; v < b.num_vertices(); ++v) {
    const int j = body::dominant_joint(b, v);
    if (j != body::kHead && j != body::kNeck && j < body::kLeftWrist) ids.push_back(v);
  }
  return ids;
}

double table_depth(const MotionView& m, const PlausibilityLimits& lim) {
  const std::vector<int64_t> ids = trunk_and_limbs(*m.body);
  const int64_t V = m.body->num_vertices();
  double deepest = 0;
  for (int64_t f = 0; f < m.frames; ++f)
    for (int64_t v : ids) {
      const float* p = m.vertices + 3 * (f * V + v);
      const geometry::Vec3d x{p[0], p[1], p[2]};
      const double h = m.table->signed_height(x);
      if (h > 0 || h < -lim.table_thickness) continue;
      const double e = m.table->edge_distance(x);
      if (e < 0) continue;
      deepest = std::max(deepest, std::min({-h, lim.table_thickness + h, e}));
    }
  return 100 * deepest;
}

// How deep the object's vertices are under the table top within its footprint (m), at frame f.
double sink(const MotionView& m, int64_t f) {
  const geometry::Mesh& mesh = m.object->mesh();
  double deepest = 0;
  for (int64_t v = 0; v < mesh.num_vertices(); ++v) {
    const V3 p = m.object_point(f, mesh.vertex(v));
    const geometry::Vec3d x{p[0], p[1], p[2]};
    if (m.table->inside_footprint(x)) deepest = std::max(deepest, -m.table->signed_height(x));
  }
  return deepest;
}

void object_before_and_after(const MotionView& m, Plausibility& out) {
  const std::array<int64_t, 2> span = contact_span(m);
  out.touched = span[0] >= 0;
  out.first_contact = span[0], out.last_contact = span[1];
  const int64_t first = out.touched ? span[0] : m.frames;
  for (int64_t f = 0; f < first; ++f) {
    out.pre_contact_motion_mm = std::max(out.pre_contact_motion_mm, 1000 * m.object_motion(0, f));
    out.pre_contact_sink_mm = std::max(out.pre_contact_sink_mm, 1000 * sink(m, f));
  }
  if (!out.touched) return;
  for (int64_t f = span[1] + 1; f < m.frames; ++f) {
    out.post_release_motion_mm = std::max(out.post_release_motion_mm, 1000 * m.object_motion(span[1], f));
    out.post_release_sink_mm = std::max(out.post_release_sink_mm, 1000 * sink(m, f));
  }
}

// Whether body vertex v holds: its strongest joint is an elbow (the forearm) or a wrist or finger joint.
std::vector<uint8_t> holding_vertices(const body::BodyModel& b) {
  static_assert(body::kJointNames[18] == "left_elbow" && body::kJointNames[19] == "right_elbow");
  std::vector<uint8_t> out(static_cast<size_t>(b.num_vertices()));
  for (int64_t v = 0; v < b.num_vertices(); ++v) {
    const int j = body::dominant_joint(b, v);
    out[v] = j == 18 || j == 19 || j >= body::kLeftWrist;
  }
  return out;
}

// The deepest an object vertex gets inside the body at frame f (m): inside by the body mesh's inside
// test, the depth its distance to the nearest body surface, unless that surface is a holding part's
// (holds[v]; the face's vertex of the largest barycentric weight). Only the object's vertices in the
// bounding box of the body's other vertices are tested, and a frame without any builds no BVH (an
// object held out in front or resting on the table costs nothing).
double object_in_body_at(const MotionView& m, int64_t f, const std::vector<uint8_t>& holds) {
  const body::BodyModel& b = *m.body;
  const geometry::Mesh& obj = m.object->mesh();
  const int64_t V = b.num_vertices();
  const float* fv = m.vertices + 3 * f * V;
  const geometry::Bounds box = geometry::bounds_of(fv, V, holds.data());
  std::vector<geometry::Vec3f> candidates;
  for (int64_t i = 0; i < obj.num_vertices(); ++i) {
    const V3 p = m.object_point(f, obj.vertex(i));
    if (box.contains(p)) candidates.push_back({float(p[0]), float(p[1]), float(p[2])});
  }
  if (candidates.empty()) return 0;
  const geometry::Scene scene(geometry::Mesh{std::vector<float>(fv, fv + 3 * V), b.faces});
  double deepest = 0;
  for (const geometry::Vec3f& q : candidates) {
    if (!scene.inside(q)) continue;
    const geometry::ClosestPoint cp = scene.closest_point(q);
    const int32_t* face = b.faces.data() + 3 * int64_t(cp.face);
    const int k = int(std::max_element(cp.bary.begin(), cp.bary.end()) - cp.bary.begin());
    if (!holds[size_t(face[k])]) deepest = std::max(deepest, std::sqrt(double(cp.sq_dist)));
  }
  return deepest;
}

// The deepest over every frame (m), frames in parallel.
double object_in_body(const MotionView& m) {
  const std::vector<uint8_t> holds = holding_vertices(*m.body);
  double deepest = 0;
#pragma omp parallel for schedule(dynamic) reduction(max : deepest)
  for (int64_t f = 0; f < m.frames; ++f) deepest = std::max(deepest, object_in_body_at(m, f, holds));
  return deepest;
}

void posture(const MotionView& m, Plausibility& out) {
  using namespace body;
  for (int64_t f = 0; f < m.frames; ++f) {
    const auto J = [&](int j) { return point(m.joint(f, j)); };
    const V3 trunk = sub(J(kNeck), J(0));
    for (int s = 0; s < 2; ++s) {
      const int hip = 1 + s, knee = 4 + s, ankle = 7 + s, shoulder = 16 + s, elbow = 18 + s, wrist = 20 + s;
      out.knee_deg = std::max(out.knee_deg, angle_deg(sub(J(knee), J(hip)), sub(J(ankle), J(knee))));
      out.elbow_deg = std::max(out.elbow_deg, angle_deg(sub(J(elbow), J(shoulder)), sub(J(wrist), J(elbow))));
      out.hip_deg = std::max(out.hip_deg, angle_deg(trunk, sub(J(hip), J(knee))));
    }
    out.spine_deg = std::max(out.spine_deg, angle_deg(sub(J(kSpine2), J(0)), sub(J(kNeck), J(kSpine2))));
    out.lean_deg = std::max(out.lean_deg, angle_deg(trunk, {0, 0, 1}));
  }
}

}  // namespace

bool Plausibility::passed(const PlausibilityLimits& l) const {
  return max_foot_glide_cm <= l.max_glide_cm && table_depth_cm <= l.max_table_depth_cm &&
         pre_contact_motion_mm <= l.max_object_motion_mm &&
         post_release_motion_mm <= l.max_object_motion_mm && pre_contact_sink_mm <= l.max_sink_mm &&
         post_release_sink_mm <= l.max_sink_mm && knee_deg <= l.max_knee_deg &&
         elbow_deg <= l.max_elbow_deg && hip_deg <= l.max_hip_deg && spine_deg <= l.max_spine_deg &&
         lean_deg <= l.max_lean_deg && (!object_in_body_mm || *object_in_body_mm <= l.max_object_in_body_mm);
}

Plausibility plausibility(const MotionView& m, const PlausibilityLimits& limits) {
  Plausibility out;
  foot(m, 7, limits, out);
  foot(m, 8, limits, out);
  out.table_depth_cm = table_depth(m, limits);
  object_before_and_after(m, out);
  // The inside test needs a closed body surface (SMPL-X's need not be).
  if (geometry::check_edges(geometry::Mesh{m.body->rest_vertices, m.body->faces}).watertight())
    out.object_in_body_mm = 1000 * object_in_body(m);
  posture(m, out);
  return out;
}

}  // namespace hoidini::eval
