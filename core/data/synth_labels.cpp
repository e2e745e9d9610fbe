#include "data/synth_labels.h"

#include <algorithm>
#include <limits>

#include "body/pose.h"
#include "body/skeleton.h"
#include "body/skinning.h"
#include "nn/check.h"

namespace hoidini::data {

using namespace body;

std::array<std::vector<int32_t>, kAnchors> anchor_regions(const BodyModel& model) {
  std::array<std::vector<int32_t>, kAnchors> regions;
  for (Side side : {Side::Left, Side::Right}) {
    const int first = side == Side::Left ? 0 : kAnchorsPerHand;
    for (int32_t v : model.parts.at(hand_part(side))) {
      const float* p = model.rest_vertices.data() + 3 * v;
      int best = first;
      double best_d = std::numeric_limits<double>::infinity();
      for (int a = first; a < first + kAnchorsPerHand; ++a) {
        const float* q = model.rest_vertices.data() + 3 * model.anchors[a];
        const double d = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]);
        if (d < best_d) best_d = d, best = a;
      }
      regions[best].push_back(v);
    }
  }
  return regions;
}

Sequence synth_sequence(const BodyModel& model, const geometry::Scene& object, const SynthMotion& m,
                        const SequenceLabels& labels) {
  const int64_t F = m.frames(), J = kJoints, A = kAnchors;
  Sequence s;
  s.id = labels.id;
  s.prompt = labels.prompt;
  s.object = labels.object;
  s.action = action_name(m.action);
  s.hand = m.hand;
  s.fps = m.fps;
  s.pose.resize(F * J * 3);
  s.trans.resize(F * 3);
  s.joints.resize(F * J * 3);
  s.object_rot.resize(F * 9);
  s.object_trans.resize(F * 3);
  s.contacts.assign(F * A, 0.f);
  s.local_points.resize(F * A * 3);
  for (int c = 0; c < 4; ++c)
    for (int k = 0; k < 3; ++k) s.table[3 * c + k] = float(m.table.corners()[c][k]);

  const auto regions = anchor_regions(model);
  std::vector<int32_t> anchor_ids(model.anchors.begin(), model.anchors.end());
  const SkinSet anchors(model, anchor_ids);
  std::array<SkinSet, 2> hands = {SkinSet(model, model.parts.at(Part::LeftHand)),
                                  SkinSet(model, model.parts.at(Part::RightHand))};
  // Where each hand vertex sits in its hand's SkinSet.
  std::array<std::vector<int32_t>, kAnchors> region_rows;
  for (int a = 0; a < A; ++a) {
    const auto& ids = hands[a < kAnchorsPerHand ? 0 : 1].vertex_ids();
    for (int32_t v : regions[a])
      region_rows[a].push_back(int32_t(std::find(ids.begin(), ids.end(), v) - ids.begin()));
  }
  for (int64_t f = 0; f < F; ++f) {
    const Pose& p = m.poses[f];
    const WorldPose w = world_pose(model, p);
    for (int j = 0; j < J; ++j) {
      const Vec3 r = rotation_vector(p.rotation(j));
      for (int k = 0; k < 3; ++k) {
        s.pose[(f * J + j) * 3 + k] = float(r[k]);
        s.joints[(f * J + j) * 3 + k] = float(w.joints[3 * j + k]);
      }
    }
    const ObjectPose& o = m.object[f];
    for (int k = 0; k < 3; ++k) {
      s.trans[f * 3 + k] = float(p.root[k]);
      s.object_trans[f * 3 + k] = float(o.translation[k]);
    }
    for (int k = 0; k < 9; ++k) s.object_rot[f * 9 + k] = float(o.rotation[k]);
    const std::vector<Vec3> anchor_world = skin_vertices(anchors, w);
    for (int a = 0; a < A; ++a) {
      const geometry::ClosestPoint c = object.closest_point(geometry::to_f(o.to_object(anchor_world[a])));
      for (int k = 0; k < 3; ++k) s.local_points[(f * A + a) * 3 + k] = c.point[k];
    }
    for (int h = 0; h < 2; ++h) {
      if (!m.engaged[f][h]) continue;
      const std::vector<Vec3> hand_world = skin_vertices(hands[h], w);
      for (int a = h * kAnchorsPerHand; a < (h + 1) * kAnchorsPerHand; ++a)
        for (int32_t row : region_rows[a])
          if (object.signed_distance(geometry::to_f(o.to_object(hand_world[row]))) < kSynthContactDistance) {
            s.contacts[f * A + a] = 1;
            break;
          }
    }
  }
  s.validate();
  return s;
}

eval::Metrics sequence_metrics(const BodyModel& model, const geometry::Scene& object, const Sequence& s) {
  return evaluate_sequence(model, object, s).metrics;
}

eval::SampleEvaluation evaluate_sequence(const BodyModel& model, const geometry::Scene& object,
                                         const Sequence& s, const eval::PromptLabels* labels,
                                         const eval::ActionClassifier* classifier) {
  const int64_t F = s.frames(), V = model.num_vertices();
  std::vector<float> verts(F * V * 3), global(F * kJoints * 9);
  const SkinSet all(model);
  for (int64_t f = 0; f < F; ++f) {
    Pose p;
    for (int j = 0; j < kJoints; ++j) {
      const float* r = s.pose.data() + (f * kJoints + j) * 3;
      const Vec3 v{r[0], r[1], r[2]};
      const double angle = geometry::norm(v);
      p.set_rotation(j, angle > 0 ? axis_angle_matrix(v, angle) : kIdentity3);
    }
    p.root = {s.trans[f * 3], s.trans[f * 3 + 1], s.trans[f * 3 + 2]};
    const WorldPose wp = world_pose(model, p);
    const std::vector<Vec3> world = skin_vertices(all, wp);
    for (int64_t v = 0; v < V; ++v)
      for (int k = 0; k < 3; ++k) verts[(f * V + v) * 3 + k] = float(world[v][k]);
    for (int64_t i = 0; i < kJoints * 9; ++i) global[f * kJoints * 9 + i] = float(wp.global[i]);
  }
  std::array<geometry::Vec3d, 4> corners;
  for (int c = 0; c < 4; ++c) corners[c] = {s.table[3 * c], s.table[3 * c + 1], s.table[3 * c + 2]};
  const geometry::Table table(corners);
  eval::MotionInput in;
  in.body = &model;
  in.body_vertices = {verts.data(), nn::Shape{F, V, 3}};
  in.joints = {s.joints.data(), nn::Shape{F, kJoints, 3}};
  in.object = &object;
  in.object_rot = {s.object_rot.data(), nn::Shape{F, 3, 3}};
  in.object_trans = {s.object_trans.data(), nn::Shape{F, 3}};
  in.table = &table;
  in.reference_contacts = {s.contacts.data(), nn::Shape{F, kAnchors}};
  eval::MetricOptions options;
  options.fps = s.fps;
  eval::SampleEvaluation e;
  e.metrics = eval::compute_metrics(in, options);
  const eval::MotionView view{&model,   F, s.fps, s.joints.data(), global.data(), verts.data(), s.object_rot.data(),
                              s.object_trans.data(), &object, &table, &e.metrics.frames};
  eval::evaluate_checks(e, view, labels, classifier);
  return e;
}

}  // namespace hoidini::data
