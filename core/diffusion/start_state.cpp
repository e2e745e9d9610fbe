#include "diffusion/start_state.h"

#include <algorithm>
#include <cmath>

#include "body/skeleton.h"
#include "body/skinning.h"
#include "data/reach.h"
#include "repr/features.h"

namespace hoidini::diffusion {

namespace {

using body::Mat3;
using body::Vec3;

// The object's spot in the body's frame: the demo's placement on the canonical table (x to the side
// of the right hand; y = the near edge's 0.35 m + 9 cm).
constexpr double kObjectSide = 0.17, kObjectAhead = 0.44;

Mat3 yaw_matrix(double yaw) {
  return body::axis_angle_matrix({0, 0, 1}, yaw);
}

void check_rigid(const float* m, const char* what) {
  for (int i = 0; i < 16; ++i) HOI_CHECK(std::isfinite(m[i]), what, ": non-finite transform entry ", i);
  HOI_CHECK(m[12] == 0 && m[13] == 0 && m[14] == 0 && m[15] == 1, what, ": the last row must be 0 0 0 1");
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double dot = 0;
      for (int k = 0; k < 3; ++k) dot += double(m[4 * i + k]) * m[4 * j + k];
      HOI_CHECK(std::abs(dot - (i == j)) < 1e-4, what, ": the rotation part is not orthonormal");
    }
  double det = 0;
  for (int k = 0; k < 3; ++k)
    det += double(m[k]) * (double(m[4 + (k + 1) % 3]) * m[8 + (k + 2) % 3] -
                           double(m[4 + (k + 2) % 3]) * m[8 + (k + 1) % 3]);
  HOI_CHECK(det > 0, what, ": the rotation part is a reflection");
}

}  // namespace

body::ObjectPose object_on_table(const geometry::Mesh& mesh, const geometry::Table& table, double x, double y,
                                 double yaw) {
  HOI_CHECK(mesh.num_vertices() > 0, "object placement: the mesh has no vertices");
  body::ObjectPose o;
  o.rotation = yaw_matrix(yaw);
  Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  for (int64_t v = 0; v < mesh.num_vertices(); ++v) {
    const Vec3 p = body::mat_vec(o.rotation, geometry::to_d(mesh.vertex(v)));
    for (int c = 0; c < 3; ++c) lo[c] = std::min(lo[c], p[c]), hi[c] = std::max(hi[c], p[c]);
  }
  const Vec3 spot{x, y, 0};
  HOI_CHECK(table.inside_footprint(spot), "object placement: (", x, ", ", y, ") is off the table");
  // The top plane's height at the spot (the table may be tilted).
  const Vec3& c0 = table.corners()[0];
  const Vec3& n = table.normal();
  const double top = c0[2] - (n[0] * (x - c0[0]) + n[1] * (y - c0[1])) / n[2];
  o.translation = {x - 0.5 * (lo[0] + hi[0]), y - 0.5 * (lo[1] + hi[1]), top - lo[2]};
  return o;
}

body::ObjectPose default_object_pose(const geometry::Mesh& mesh, const geometry::Table& table,
                                     const StartPose& start) {
  const Vec3 spot = body::mat_vec(yaw_matrix(start.yaw), {kObjectSide, kObjectAhead, 0});
  return object_on_table(mesh, table, start.x + spot[0], start.y + spot[1], start.yaw);
}

body::Pose standing_pose(const body::BodyModel& model, const StartPose& start) {
  // Where the demo's and the synthetic data's motions begin and end, turned and moved to the start.
  body::Pose p = data::standing_pose(model);
  p.set_rotation(0, body::mul(yaw_matrix(start.yaw), p.rotation(0)));
  p.root = {start.x, start.y, p.root[2]};
  return p;
}

StartState canonical_start(const body::BodyModel& model, const geometry::Mesh& object, const SceneSpec& scene,
                           const repr::Normalizer& normalizer, int64_t frames) {
  HOI_CHECK(frames >= 3, "start state: needs at least 3 frames, got ", frames);
  HOI_CHECK(object.num_vertices() > 0, "start state: the object mesh has no vertices");
  const int64_t J = body::kJoints, A = body::kAnchors, C = frames;
  const body::Pose pose = standing_pose(model, scene.start);
  const body::WorldPose world = body::world_pose(model, pose);
  const body::ObjectPose obj =
      scene.object ? *scene.object : default_object_pose(object, scene.table, scene.start);

  // Each anchor's nearest object vertex, in the mesh frame.
  const body::SkinSet anchors(model, std::vector<int32_t>(model.anchors.begin(), model.anchors.end()));
  const std::vector<Vec3> anchor_world = body::skin_vertices(anchors, world);
  std::vector<float> local(A * 3);
  for (int64_t a = 0; a < A; ++a) {
    const Vec3 q = obj.to_object(anchor_world[a]);
    double best = INFINITY;
    for (int64_t v = 0; v < object.num_vertices(); ++v) {
      const float* p = object.vertex(v);
      const double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2], d = dx * dx + dy * dy + dz * dz;
      if (d < best) best = d, std::copy_n(p, 3, local.begin() + a * 3);
    }
  }

  std::vector<float> rot(C * J * 9), trans(C * 3), joints(C * J * 3), orot(C * 9), otrans(C * 3),
      contacts(C * A, 0.f), points(C * A * 3);
  for (int64_t f = 0; f < C; ++f) {
    std::copy(pose.local.begin(), pose.local.end(), rot.begin() + f * J * 9);
    std::copy(pose.root.begin(), pose.root.end(), trans.begin() + f * 3);
    std::copy(world.joints.begin(), world.joints.end(), joints.begin() + f * J * 3);
    std::copy(obj.rotation.begin(), obj.rotation.end(), orot.begin() + f * 9);
    std::copy(obj.translation.begin(), obj.translation.end(), otrans.begin() + f * 3);
    std::copy(local.begin(), local.end(), points.begin() + f * A * 3);
  }
  const repr::Motion<const float> motion{{rot.data(), {C, J, 3, 3}}, {trans.data(), {C, 3}},
                                         {joints.data(), {C, J, 3}}, {orot.data(), {C, 3, 3}},
                                         {otrans.data(), {C, 3}},    {contacts.data(), {C, A}},
                                         {points.data(), {C, A, 3}}};
  StartState s;
  s.frames = C;
  s.features.resize(C * repr::kFeatureDim);
  std::vector<float> tfms(C * 16);
  const View<float> fv(s.features.data(), {C, repr::kFeatureDim});
  repr::encode<float>(fv, View<float>(tfms.data(), {C, 4, 4}), motion);
  normalizer.normalize<float>(fv, fv);
  std::copy_n(tfms.begin(), 16, s.decode_tfm.begin());
  return s;
}

StartState start_from_features(CView<float> features, CView<float> decode_tfm) {
  HOI_CHECK(features.shape.rank == 2 && features.shape[1] == repr::kFeatureDim && features.shape[0] >= 1,
            "start state: features must be [frames, ", repr::kFeatureDim, "], got ", features.shape.str());
  HOI_CHECK(decode_tfm.numel() == 16, "start state: the transform must be [4, 4], got ",
            decode_tfm.shape.str());
  for (int64_t i = 0; i < features.numel(); ++i)
    HOI_CHECK(std::isfinite(features.data[i]), "start state: non-finite feature at frame ",
              i / repr::kFeatureDim, ", index ", i % repr::kFeatureDim);
  check_rigid(decode_tfm.data, "start state");
  StartState s;
  s.frames = features.shape[0];
  s.features.assign(features.begin(), features.end());
  std::copy_n(decode_tfm.data, 16, s.decode_tfm.begin());
  return s;
}

StartState start_from_sequence(const data::Sequence& seq, int64_t first, int64_t frames,
                               const repr::Normalizer& normalizer) {
  seq.validate();
  const int64_t n = seq.frames(), D = repr::kFeatureDim;
  HOI_CHECK(frames >= 1 && first >= 0 && first + frames <= n, "start state: frames [", first, ", ",
            first + frames, ") outside sequence '", seq.id, "' of ", n, " frames");
  std::vector<float> feats(n * D), tfms(n * 16);
  repr::encode<float>(View<float>(feats.data(), {n, D}), View<float>(tfms.data(), {n, 4, 4}),
                      seq.motion(0, n));
  StartState s;
  s.frames = frames;
  s.features.assign(feats.begin() + first * D, feats.begin() + (first + frames) * D);
  const View<float> fv(s.features.data(), {frames, D});
  normalizer.normalize<float>(fv, fv);
  std::copy_n(tfms.begin() + first * 16, 16, s.decode_tfm.begin());
  return s;
}

}  // namespace hoidini::diffusion
