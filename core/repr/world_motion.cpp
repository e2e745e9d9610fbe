#include "repr/world_motion.h"

#include "body/kinematics.h"
#include "nn/arena.h"
#include "repr/features.h"

namespace hoidini::repr {

WorldMotion world_motion(nn::CView<float> features, nn::CView<float> tfm, const Normalizer& normalizer,
                         const body::BodyModel& body, const body::SkinSet* skin) {
  HOI_CHECK(features.shape.rank == 2 && features.shape[1] == kFeatureDim, "world motion: features must be [F, ",
            kFeatureDim, "], got ", features.shape.str());
  const int64_t F = features.shape[0], J = body::kJoints, A = body::kAnchors;
  WorldMotion m;
  m.frames = F;
  m.local_rot.resize(F * J * 9);
  m.global_rot.resize(F * J * 9);
  m.trans.resize(F * 3);
  m.joints.resize(F * J * 3);
  m.object_rot.resize(F * 9);
  m.object_trans.resize(F * 3);
  m.contacts.resize(F * A);
  m.local_points.resize(F * A * 3);
  std::vector<float> raw(F * kFeatureDim);
  nn::Arena scratch(size_t{4} << 20);
  normalizer.denormalize<float>(nn::View<float>(raw.data(), {F, kFeatureDim}), features);
  decode<float>({{m.local_rot.data(), {F, J, 3, 3}},
                 {m.trans.data(), {F, 3}},
                 {},
                 {m.object_rot.data(), {F, 3, 3}},
                 {m.object_trans.data(), {F, 3}},
                 {m.contacts.data(), {F, A}},
                 {m.local_points.data(), {F, A, 3}}},
                nn::CView<float>(raw.data(), {F, kFeatureDim}), tfm, scratch);
  const nn::CView<float> lrot(m.local_rot.data(), {F, J, 3, 3});
  body::forward_kinematics<float>(nn::View<float>(m.global_rot.data(), {F, J, 3, 3}),
                                  nn::View<float>(m.joints.data(), {F, J, 3}), lrot,
                                  nn::CView<float>(m.trans.data(), {F, 3}),
                                  nn::CView<float>(body.rest_joints.data(), {J, 3}));
  if (skin) {
    const int64_t n = skin->size();
    m.vertices.resize(F * n * 3);
    body::skin_forward<float>(nn::View<float>(m.vertices.data(), {F, n, 3}), {}, *skin,
                              nn::CView<float>(m.global_rot.data(), {F, J, 3, 3}),
                              nn::CView<float>(m.joints.data(), {F, J, 3}),
                              body.has_pose_dirs() ? lrot : nn::CView<float>(), scratch);
  }
  return m;
}

}  // namespace hoidini::repr
