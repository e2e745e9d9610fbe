// Parity of core/repr's decode with its PyTorch twin (tests/reference/twin_features.py), live, in
// float32: the decoded motion, then forward kinematics and skinning with pose blend shapes on a small
// random body, and the gradients to the features that autograd gives for random cotangents on all
// of them. The "reference_path" case runs the twin in float64 along the reference's route through
// axis-angle, which our decode skips.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "body/kinematics.h"
#include "body/skinning.h"
#include "repr/features.h"
#include "support/body_fixture.h"
#include "support/parity.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

using namespace hoidini::repr;
using body::BodyModel;
using body::kJoints;

constexpr double kTol = 1e-4;

const char* const kDecoded[] = {"local_rot",    "trans",    "joints",      "object_rot",
                                "object_trans", "contacts", "local_points"};

void features_case(const std::string& c) {
  auto f = run_twin("twin_features.py", {"--case", c}, "features_" + c);
  const BodyModel model = read_twin_body(f);
  const auto ids = read_ints(f, "input.vertex_ids");
  const body::SkinSet set(model, std::vector<int32_t>(ids.begin(), ids.end()));
  const Tensor x = read_tensor(f, "input.features"), tfm = read_tensor(f, "input.tfm");

  std::vector<Tensor> out, cot;
  for (const char* name : kDecoded) {
    out.push_back(zeros_like(read_tensor(f, std::string("output.") + name)));
    cot.push_back(read_tensor(f, std::string("cotangent.") + name));
  }
  auto motion = [](std::vector<Tensor>& t) {
    return Motion<float>{t[0].view(), t[1].view(), t[2].view(), t[3].view(),
                         t[4].view(), t[5].view(), t[6].view()};
  };
  nn::Arena arena(1 << 20);
  decode<float>(motion(out), x.cview(), tfm.cview(), arena);
  for (size_t k = 0; k < out.size(); ++k)
    expect_match(f, std::string("output.") + kDecoded[k], out[k].cview(), kTol);

  // Forward kinematics and skinning of the decoded body.
  const Tensor& local = out[0];
  const CView<float> rest(model.rest_joints.data(), {kJoints, 3});
  Tensor global = zeros_like(local), fk_joints = zeros_like(read_tensor(f, "output.fk_joints"));
  Tensor verts = zeros_like(read_tensor(f, "output.verts")), v_posed = zeros_like(verts);
  body::forward_kinematics<float>(global.view(), fk_joints.view(), local.cview(), out[1].cview(), rest);
  body::skin_forward<float>(verts.view(), v_posed.view(), set, global.cview(), fk_joints.cview(),
                            local.cview(), arena);
  expect_match(f, "output.fk_joints", fk_joints.cview(), kTol);
  expect_match(f, "output.verts", verts.cview(), kTol);

  // Backward: skinning, forward kinematics, then decode with the direct cotangents added.
  Tensor d_global = zeros_like(global), d_fk_joints = zeros_like(fk_joints), d_local = zeros_like(local),
         d_trans = zeros_like(out[1]);
  body::skin_backward<float>(d_global.view(), d_fk_joints.view(), d_local.view(),
                             read_tensor(f, "cotangent.verts").cview(), set, global.cview(), local.cview(),
                             v_posed.cview(), arena);
  const Tensor c_fk = read_tensor(f, "cotangent.fk_joints");
  for (size_t i = 0; i < d_fk_joints.data.size(); ++i) d_fk_joints.data[i] += c_fk.data[i];
  body::forward_kinematics_backward<float>(d_local.view(), d_trans.view(), d_global.cview(),
                                           d_fk_joints.cview(), local.cview(), global.cview(), rest, true);
  for (size_t i = 0; i < d_local.data.size(); ++i) cot[0].data[i] += d_local.data[i];
  for (size_t i = 0; i < d_trans.data.size(); ++i) cot[1].data[i] += d_trans.data[i];
  Tensor d_features = zeros_like(x);
  const Motion<float> g = motion(cot);
  decode_backward<float>(
      d_features.view(),
      {g.local_rot, g.trans, g.joints, g.object_rot, g.object_trans, g.contacts, g.local_points}, x.cview(),
      tfm.cview(), arena);
  expect_match(f, "grad.features", d_features.cview(), kTol);
}

TEST(ParityFeatures, DecodeKinematicsSkinning) {
  features_case("decode");
}

TEST(ParityFeatures, ReferencePathThroughAxisAngle) {
  features_case("reference_path");
}

}  // namespace
}  // namespace hoidini::test
