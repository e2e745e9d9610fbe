#include "eval/sample_metrics.h"

#include "body/kinematics.h"
#include "body/skinning.h"
#include "losses/contact.h"
#include "nn/arena.h"
#include "repr/features.h"

namespace hoidini::eval {

using nn::CView;
using nn::View;

Metrics sample_metrics(const SampleMetricsInput& in) {
  HOI_CHECK(in.body && in.object && !in.contact_vertices.empty() && in.table && in.normalizer,
            "sample metrics: body, object, contact vertices, table and normaliser are required");
  HOI_CHECK(in.features.shape.rank == 2 && in.features.shape[1] == repr::kFeatureDim,
            "sample metrics: features must be [F, 721], got ", in.features.shape.str());
  const int64_t F = in.features.shape[0], J = body::kJoints, A = body::kAnchors, D = repr::kFeatureDim;
  const int64_t V = in.body->num_vertices();
  std::vector<float> raw(F * D), lrot(F * J * 9), trans(F * 3), orot(F * 9), otrans(F * 3), contacts(F * A),
      local(F * A * 3), grot(F * J * 9), joints(F * J * 3), verts(F * V * 3), targets(F * A * 3);
  nn::Arena scratch(size_t{16} << 20);
  in.normalizer->denormalize<float>(View<float>(raw.data(), {F, D}), in.features);
  repr::decode<float>({{lrot.data(), {F, J, 3, 3}},
                       {trans.data(), {F, 3}},
                       {},
                       {orot.data(), {F, 3, 3}},
                       {otrans.data(), {F, 3}},
                       {contacts.data(), {F, A}},
                       {local.data(), {F, A, 3}}},
                      CView<float>(raw.data(), {F, D}), in.decode_tfm, scratch);
  body::forward_kinematics<float>(View<float>(grot.data(), {F, J, 3, 3}), View<float>(joints.data(), {F, J, 3}),
                                  CView<float>(lrot.data(), {F, J, 3, 3}), CView<float>(trans.data(), {F, 3}),
                                  CView<float>(in.body->rest_joints.data(), {J, 3}));
  const body::SkinSet all(*in.body);
  body::skin_forward<float>(View<float>(verts.data(), {F, V, 3}), {}, all, CView<float>(grot.data(), {F, J, 3, 3}),
                            CView<float>(joints.data(), {F, J, 3}),
                            in.body->has_pose_dirs() ? CView<float>(lrot.data(), {F, J, 3, 3}) : CView<float>(),
                            scratch);
  const bool planned = !in.target_contacts.empty();
  const CView<float> tc = planned ? in.target_contacts : CView<float>(contacts.data(), {F, A});
  const CView<float> tl = planned ? in.target_local_points : CView<float>(local.data(), {F, A, 3});
  const CView<float> tr = planned ? in.target_rot : CView<float>(orot.data(), {F, 3, 3});
  const CView<float> tt = planned ? in.target_trans : CView<float>(otrans.data(), {F, 3});
  losses::contact_targets<float>(View<float>(targets.data(), {1, F, A, 3}), tl.reshape({1, F, A, 3}),
                                 tr.reshape({1, F, 3, 3}), tt.reshape({1, F, 3}), in.contact_vertices);
  MotionInput m;
  m.body = in.body;
  m.body_vertices = {verts.data(), {F, V, 3}};
  m.joints = {joints.data(), {F, J, 3}};
  m.object = in.object;
  m.object_rot = {orot.data(), {F, 3, 3}};
  m.object_trans = {otrans.data(), {F, 3}};
  m.table = in.table;
  m.contacts = tc;
  m.targets = {targets.data(), {F, A, 3}};
  m.goals = &in.goals;
  m.reference_contacts = in.reference_contacts;
  MetricOptions options;
  options.fps = in.fps;
  return compute_metrics(m, options);
}

}  // namespace hoidini::eval
