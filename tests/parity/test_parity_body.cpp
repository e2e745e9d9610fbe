// Parity of core/body with its PyTorch twin (tests/reference/twin_body.py), live, in float32:
// PyTorch3D's rotation conversions, SMPL-X's forward kinematics and lbs() with pose blend shapes,
// outputs and the gradients autograd gives for random cotangents.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <map>
#include <string>

#include "body/kinematics.h"
#include "body/rotations.h"
#include "body/skinning.h"
#include "support/body_fixture.h"
#include "support/parity.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

using namespace hoidini::body;

constexpr double kTol = 1e-4;

nn::SafeTensorsFile twin(const std::string& c) {
  return run_twin("twin_body.py", {"--case", c}, "body_" + c);
}

struct Conversion {
  std::function<void(View<float>, CView<float>)> fwd;
  std::function<void(View<float>, CView<float>, CView<float>)> bwd;
};
#define CONV(fn)                                                                                 \
  Conversion {                                                                                   \
    [](View<float> y, CView<float> x) { fn<float>(y, x); },                                      \
        [](View<float> dx, CView<float> dy, CView<float> x) { fn##_backward<float>(dx, dy, x); } \
  }
Conversion euler(bool to_matrix, EulerOrder o) {
  if (to_matrix)
    return {[o](View<float> y, CView<float> x) { euler_to_matrix<float>(y, x, o); },
            [o](View<float> dx, CView<float> dy, CView<float> x) {
              euler_to_matrix_backward<float>(dx, dy, x, o);
            }};
  return {[o](View<float> y, CView<float> x) { matrix_to_euler<float>(y, x, o); },
          [o](View<float> dx, CView<float> dy, CView<float> x) {
            matrix_to_euler_backward<float>(dx, dy, x, o);
          }};
}

TEST(ParityBody, Rotations) {
  auto f = twin("rotations");
  const std::map<std::string, Conversion> convs = {
      {"axis_angle_to_quaternion", CONV(axis_angle_to_quaternion)},
      {"quaternion_to_axis_angle", CONV(quaternion_to_axis_angle)},
      {"quaternion_to_matrix", CONV(quaternion_to_matrix)},
      {"matrix_to_quaternion", CONV(matrix_to_quaternion)},
      {"axis_angle_to_matrix", CONV(axis_angle_to_matrix)},
      {"matrix_to_axis_angle", CONV(matrix_to_axis_angle)},
      {"rotation_6d_to_matrix", CONV(rotation_6d_to_matrix)},
      {"matrix_to_rotation_6d",
       {[](View<float> y, CView<float> x) { matrix_to_rotation_6d<float>(y, x); },
        [](View<float> dx, CView<float> dy, CView<float>) {
          matrix_to_rotation_6d_backward<float>(dx, dy);
        }}},
      {"euler_zyx_to_matrix", euler(true, EulerOrder::ZYX)},
      {"euler_xyz_to_matrix", euler(true, EulerOrder::XYZ)},
      {"matrix_to_euler_zyx", euler(false, EulerOrder::ZYX)},
      {"matrix_to_euler_xyz", euler(false, EulerOrder::XYZ)},
      {"rotation_z", CONV(rotation_z)},
  };
  for (const auto& [name, c] : convs) {
    SCOPED_TRACE(name);
    Tensor x = read_tensor(f, "input." + name), y = zeros_like(read_tensor(f, "output." + name));
    Tensor dy = read_tensor(f, "cotangent." + name), dx = zeros_like(x);
    c.fwd(y.view(), x.cview());
    expect_match(f, "output." + name, y.cview(), kTol);
    c.bwd(dx.view(), dy.cview(), x.cview());
    expect_match(f, "grad." + name, dx.cview(), kTol);
  }
}

TEST(ParityBody, ForwardKinematics) {
  auto f = twin("fk");
  Tensor local = read_tensor(f, "input.local_rot"), trans = read_tensor(f, "input.trans");
  Tensor rest = read_tensor(f, "model.rest_joints");
  Tensor global = zeros_like(read_tensor(f, "output.global_rot")),
         joints = zeros_like(read_tensor(f, "output.joints"));
  forward_kinematics<float>(global.view(), joints.view(), local.cview(), trans.cview(), rest.cview());
  expect_match(f, "output.global_rot", global.cview(), kTol);
  expect_match(f, "output.joints", joints.cview(), kTol);
  Tensor dl = zeros_like(local), dt = zeros_like(trans);
  forward_kinematics_backward<float>(dl.view(), dt.view(), read_tensor(f, "cotangent.global_rot").cview(),
                                     read_tensor(f, "cotangent.joints").cview(), local.cview(),
                                     global.cview(), rest.cview());
  expect_match(f, "grad.local_rot", dl.cview(), kTol);
  expect_match(f, "grad.trans", dt.cview(), kTol);
}

std::vector<int32_t> read_ids(const nn::SafeTensorsFile& f) {
  const auto ids = read_ints(f, "input.vertex_ids");
  return {ids.begin(), ids.end()};
}

void lbs_case(const std::string& c, bool blend) {
  auto f = twin(c);
  const BodyModel m = read_twin_body(f);
  const SkinSet set(m, read_ids(f));
  Tensor global = read_tensor(f, "input.global_rot"), joints = read_tensor(f, "input.joints");
  Tensor local = blend ? read_tensor(f, "input.local_rot") : zeros_like(global);
  const CView<float> lv = blend ? local.cview() : CView<float>();
  Tensor verts = zeros_like(read_tensor(f, "output.verts"));
  nn::Arena arena(1 << 20);
  skin_forward<float>(verts.view(), {}, set, global.cview(), joints.cview(), lv, arena);
  expect_match(f, "output.verts", verts.cview(), kTol);
  Tensor dg = zeros_like(global), dj = zeros_like(joints), dl = zeros_like(global);
  skin_backward<float>(dg.view(), dj.view(), blend ? dl.view() : View<float>(),
                       read_tensor(f, "cotangent.verts").cview(), set, global.cview(), lv, {}, arena);
  expect_match(f, "grad.global_rot", dg.cview(), kTol);
  expect_match(f, "grad.joints", dj.cview(), kTol);
  if (blend) expect_match(f, "grad.local_rot", dl.cview(), kTol);
}
TEST(ParityBody, SkinningWithoutPoseBlendShapes) {
  lbs_case("lbs_plain", false);
}
TEST(ParityBody, SkinningWithPoseBlendShapes) {
  lbs_case("lbs_pose_dirs", true);
}
TEST(ParityBody, SkinningVertexSubset) {
  lbs_case("lbs_subset", true);
}

// local rotations + root translation -> FK -> skinning with pose blend shapes, a loss on vertices and
// joints: the composition the representation decoder and DNO run.
TEST(ParityBody, KinematicsAndSkinning) {
  auto f = twin("body");
  const BodyModel m = read_twin_body(f);
  const SkinSet set(m, read_ids(f));
  Tensor local = read_tensor(f, "input.local_rot"), trans = read_tensor(f, "input.trans");
  Tensor joints = zeros_like(read_tensor(f, "output.joints")),
         verts = zeros_like(read_tensor(f, "output.verts"));
  Tensor global = zeros_like(local), vposed = zeros_like(verts);
  const CView<float> rest(m.rest_joints.data(), {kJoints, 3});
  nn::Arena arena(1 << 20);
  forward_kinematics<float>(global.view(), joints.view(), local.cview(), trans.cview(), rest);
  skin_forward<float>(verts.view(), vposed.view(), set, global.cview(), joints.cview(), local.cview(), arena);
  expect_match(f, "output.verts", verts.cview(), kTol);
  expect_match(f, "output.joints", joints.cview(), kTol);
  Tensor dg = zeros_like(global), dj = zeros_like(joints), dl = zeros_like(local), dt = zeros_like(trans);
  skin_backward<float>(dg.view(), dj.view(), dl.view(), read_tensor(f, "cotangent.verts").cview(), set,
                       global.cview(), local.cview(), vposed.cview(), arena);
  const Tensor cj = read_tensor(f, "cotangent.joints");
  for (size_t i = 0; i < dj.data.size(); ++i) dj.data[i] += cj.data[i];
  forward_kinematics_backward<float>(dl.view(), dt.view(), dg.cview(), dj.cview(), local.cview(),
                                     global.cview(), rest, true);
  expect_match(f, "grad.local_rot", dl.cview(), kTol);
  expect_match(f, "grad.trans", dt.cview(), kTol);
}

}  // namespace
}  // namespace hoidini::test
