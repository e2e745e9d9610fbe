#include "eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include "body/skeleton.h"
#include "geometry/vec.h"
#include "nn/check.h"

namespace hoidini::eval {

namespace {

using geometry::Bounds;
using geometry::Mesh;
using geometry::norm;
using geometry::Scene;
using geometry::Vec3d;
using geometry::Vec3f;

// Distance from p to the box (0 inside it).
double box_distance(const Bounds& b, const Vec3f& p) {
  double s = 0;
  for (int c = 0; c < 3; ++c) {
    const double d = std::max({double(b.lo[c]) - p[c], 0.0, double(p[c]) - b.hi[c]});
    s += d * d;
  }
  return std::sqrt(s);
}

void check_frames(nn::CView<float> v, std::initializer_list<int64_t> trailing, int64_t frames,
                  const char* what) {
  nn::Shape s;
  s.rank = 1 + static_cast<int>(trailing.size());
  s.dims[0] = frames;
  int d = 1;
  for (int64_t t : trailing) s.dims[d++] = t;
  check_shape(v.shape, s, what);
}

}  // namespace

Metrics compute_metrics(const MotionInput& in, const MetricOptions& opt) {
  HOI_CHECK(in.body && in.object && in.table, "compute_metrics: body, object and table are required");
  const body::BodyModel& body = *in.body;
  HOI_CHECK(in.body_vertices.shape.rank == 3 && in.body_vertices.shape[1] == body.num_vertices() &&
                in.body_vertices.shape[2] == 3,
            "compute_metrics: body vertices ", in.body_vertices.shape.str(), " are not [F, ",
            body.num_vertices(), ", 3]");
  const int64_t frames = in.body_vertices.shape[0], nv = body.num_vertices();
  check_frames(in.joints, {body::kJoints, 3}, frames, "compute_metrics joints");
  check_frames(in.object_rot, {3, 3}, frames, "compute_metrics object_rot");
  check_frames(in.object_trans, {3}, frames, "compute_metrics object_trans");
  if (!in.contacts.empty()) {
    check_frames(in.contacts, {body::kAnchors}, frames, "compute_metrics contacts");
    check_frames(in.targets, {body::kAnchors, 3}, frames, "compute_metrics targets");
  }
  if (!in.reference_contacts.empty())
    check_frames(in.reference_contacts, {body::kAnchors}, frames, "compute_metrics reference_contacts");

  const Mesh& obj = in.object->mesh();
  const Bounds obj_box = geometry::bounds(obj);
  const geometry::Table& table = *in.table;
  const std::vector<int32_t>* hand_parts[2] = {&body.parts.at(body::Part::LeftHand),
                                               &body.parts.at(body::Part::RightHand)};
  const double dc = opt.contact_distance;

  std::vector<FrameMetrics> res(static_cast<size_t>(frames));
#pragma omp parallel for schedule(dynamic)
  for (int64_t f = 0; f < frames; ++f) {
    FrameMetrics& out = res[f];
    const float* r = in.object_rot.data + 9 * f;
    const float* t = in.object_trans.data + 3 * f;
    const float* bv = in.body_vertices.data + 3 * nv * f;

    out.resting = table.at_table_height(obj, r, t, opt.table_tolerance);

    // Body vertices in the object's rest frame, with their distance to its bounding box.
    std::vector<double> box_dist(static_cast<size_t>(nv));
    std::vector<Vec3f> rest(static_cast<size_t>(nv));
    for (int64_t v = 0; v < nv; ++v) {
      rest[v] = geometry::to_f(geometry::rest_point(r, t, bv + 3 * v));
      box_dist[v] = box_distance(obj_box, rest[v]);
    }
    const auto touches = [&](int64_t v) {  // within the contact distance, or inside
      if (box_dist[v] > dc) return false;
      if (in.object->inside(rest[v])) return true;
      return double(in.object->closest_point(rest[v]).sq_dist) <= dc * dc;
    };
    for (int h = 0; h < 2; ++h)
      out.hand_contact[h] = std::any_of(hand_parts[h]->begin(), hand_parts[h]->end(), touches);
    if (out.resting) continue;

    double depth = 0;
    bool inside = false;
    for (int64_t v = 0; v < nv; ++v) {
      if (box_dist[v] > 0 || !in.object->inside(rest[v])) continue;
      inside = true;
      depth = std::max(depth, std::sqrt(double(in.object->closest_point(rest[v]).sq_dist)));
    }
    // Object vertices in the body: its BVH only when some vertex falls in the body's bounding box.
    const Bounds body_box = geometry::bounds_of(bv, nv);
    std::optional<Scene> body_scene;
    for (int64_t i = 0; i < obj.num_vertices(); ++i) {
      const Vec3d w = geometry::posed_point(r, t, obj.vertex(i));
      const Vec3f p{float(w[0]), float(w[1]), float(w[2])};
      if (box_distance(body_box, p) > 0) continue;
      if (!body_scene) {
        Mesh m;
        m.vertices.assign(bv, bv + 3 * nv);
        m.faces = body.faces;
        body_scene.emplace(std::move(m));
      }
      if (!body_scene->inside(p)) continue;
      inside = true;
      depth = std::max(depth, std::sqrt(double(body_scene->closest_point(p).sq_dist)));
    }
    out.penetrating = inside;
    if (inside) {
      out.depth_mm = 1000 * depth;
      continue;
    }
    // Shortest distance: nearest boxes first, stopping once no box is nearer than the best point.
    std::vector<std::pair<double, int64_t>> order(static_cast<size_t>(nv));
    for (int64_t v = 0; v < nv; ++v) order[v] = {box_dist[v], v};
    std::sort(order.begin(), order.end());
    double best = std::numeric_limits<double>::infinity();
    for (const auto& [lb, v] : order) {
      if (lb >= best) break;
      best = std::min(best, std::sqrt(double(in.object->closest_point(rest[v]).sq_dist)));
    }
    out.distance_mm = 1000 * best;
  }

  Metrics m;
  double pen_sum = 0, float_sum = 0;
  for (const FrameMetrics& fr : res) {
    m.frames.push_back(fr);
    m.resting_frames += fr.resting;
    if (fr.resting) continue;
    if (fr.penetrating) {
      pen_sum += fr.depth_mm;
      ++m.penetration_frames;
    } else {
      float_sum += fr.distance_mm;
      ++m.floating_frames;
    }
  }
  if (m.penetration_frames) m.penetration_mm = pen_sum / double(m.penetration_frames);
  if (m.floating_frames) m.floating_mm = float_sum / double(m.floating_frames);

  if (!in.contacts.empty()) {
    double sum = 0, surface_sum = 0;
    for (int64_t f = 0; f < frames; ++f)
      for (int a = 0; a < body::kAnchors; ++a) {
        if (!(in.contacts.data[f * body::kAnchors + a] > float(opt.contact_threshold))) continue;
        const float* p = in.body_vertices.data + 3 * (nv * f + body.anchors[a]);
        const float* q = in.targets.data + 3 * (f * body::kAnchors + a);
        sum += norm(Vec3d{double(p[0]) - q[0], double(p[1]) - q[1], double(p[2]) - q[2]});
        const Vec3f rest =
            geometry::to_f(geometry::rest_point(in.object_rot.data + 9 * f, in.object_trans.data + 3 * f, p));
        surface_sum += std::sqrt(double(in.object->closest_point(rest).sq_dist));
        ++m.active_anchors;
      }
    if (m.active_anchors) {
      m.contact_distance_mm = 1000 * sum / double(m.active_anchors);
      m.anchor_surface_mm = 1000 * surface_sum / double(m.active_anchors);
    }
  }

  if (in.goals) {
    double sum = 0;
    for (const losses::GoalPose& g : *in.goals) {
      HOI_CHECK(g.trans.size() == 3, "compute_metrics: a goal must have one sample's target");
      for (int64_t f : g.frames) {
        if (f < 0 || f >= frames) continue;
        const float* t = in.object_trans.data + 3 * f;
        sum += norm(Vec3d{double(t[0]) - g.trans[0], double(t[1]) - g.trans[1], double(t[2]) - g.trans[2]});
        ++m.goal_frames;
      }
    }
    if (m.goal_frames) m.goal_error_cm = 100 * sum / double(m.goal_frames);
  }

  const auto joint = [&](int64_t f, int j) { return in.joints.data + 3 * (f * body::kJoints + j); };
  if (frames > 0) {
    double floor = std::numeric_limits<double>::infinity();
    for (int64_t f = 0; f < frames; ++f)
      floor = std::min({floor, double(joint(f, body::kLeftFoot)[2]), double(joint(f, body::kRightFoot)[2])});
    const std::pair<int, double> feet[4] = {
        {7, 0.08}, {8, 0.08}, {body::kLeftFoot, 0.04}, {body::kRightFoot, 0.04}};  // ankles, toes
    double skate = 0;
    for (const auto& [j, height] : feet) {
      double s = 0;
      for (int64_t f = 0; f + 1 < frames; ++f) {
        const double h = double(joint(f, j)[2]) - floor;
        if (!(h < height)) continue;
        const double dx = double(joint(f + 1, j)[0]) - joint(f, j)[0],
                     dy = double(joint(f + 1, j)[1]) - joint(f, j)[1];
        s += std::hypot(dx, dy) * (2 - std::pow(2.0, h / height));
      }
      skate += s / double(frames);
    }
    m.foot_skate_cm = 100 * skate / 4;
  }

  if (frames >= 4) {
    const double f3 = opt.fps * opt.fps * opt.fps;
    double sum = 0;
    for (int64_t w = 0; w + 3 < frames; ++w)
      for (int j = 0; j < body::kJoints; ++j) {
        double s2 = 0;
        for (int c = 0; c < 3; ++c) {
          const double d = double(joint(w + 3, j)[c]) - 3.0 * joint(w + 2, j)[c] + 3.0 * joint(w + 1, j)[c] -
                           double(joint(w, j)[c]);
          s2 += d * d;
        }
        sum += std::sqrt(s2) * f3;
      }
    m.jitter = sum / (double(frames - 3) * body::kJoints);
  }

  if (!in.reference_contacts.empty()) {
    m.has_reference = true;
    for (int64_t f = 0; f < frames; ++f)
      for (int h = 0; h < 2; ++h) {
        const float* c = in.reference_contacts.data + f * body::kAnchors + h * body::kAnchorsPerHand;
        const bool ref = std::any_of(c, c + body::kAnchorsPerHand, [](float x) { return x > 0.5f; });
        const bool got = res[f].hand_contact[h];
        m.contact_tp += got && ref;
        m.contact_fp += got && !ref;
        m.contact_fn += !got && ref;
      }
    const auto ratio = [](int64_t a, int64_t b) { return b > 0 ? double(a) / double(b) : 0.0; };
    m.contact_precision = ratio(m.contact_tp, m.contact_tp + m.contact_fp);
    m.contact_recall = ratio(m.contact_tp, m.contact_tp + m.contact_fn);
    const double pr = m.contact_precision + m.contact_recall;
    m.contact_f1 = pr > 0 ? 2 * m.contact_precision * m.contact_recall / pr : 0;
  }
  return m;
}

}  // namespace hoidini::eval
