#include "support/train_fixture.h"

#include <cmath>
#include <filesystem>
#include <numbers>

#include "body/builtin_body.h"
#include "body/pose.h"
#include "body/rotations.h"
#include "body/skeleton.h"
#include "nn/rng.h"
#include "support/assets.h"

namespace hoidini::test {

namespace {

constexpr int kJ = body::kJoints, kA = body::kAnchors;

const std::array<float, 12> kTable = {-0.5f, 0.35f, 0.75f, 0.5f,  0.35f, 0.75f,
                                      0.5f,  0.95f, 0.75f, -0.5f, 0.95f, 0.75f};

void append(std::vector<float>& out, const double* v, int n) {
  for (int i = 0; i < n; ++i) out.push_back(static_cast<float>(v[i]));
}

}  // namespace

data::Sequence simple_sequence(const body::BodyModel& model, const std::string& id, const std::string& object,
                               bool carry, int64_t frames, uint64_t seed, double knee) {
  nn::Rng rng(seed);
  data::Sequence s;
  s.id = id;
  s.object = object;
  s.action = carry ? "carry" : "point";
  s.hand = "right";
  s.prompt = carry ? "The person carries the " + object + "." : "The person points at the " + object + ".";
  s.table = kTable;
  const double heading0 = rng.uniform(-std::numbers::pi, std::numbers::pi), sway = rng.uniform(0.1, 0.4);
  const double x0 = rng.uniform(-0.5, 0.5), y0 = rng.uniform(-0.5, 0.5), speed = rng.uniform(0.005, 0.02);
  const double swing = rng.uniform(0.3, 0.8), rate = rng.uniform(0.15, 0.3), phase = rng.uniform(0, 6.28);
  const double reach = carry ? 0 : rng.uniform(0.6, 1.2);  // pointing lifts the arm forward
  std::vector<double> anchor_points(kA * 3);
  for (double& p : anchor_points) p = 0.03 * rng.normal();
  const body::Pose rest = body::rest_pose(model);
  const body::ArmJoints right = body::arm_joints(body::Side::Right),
                        left = body::arm_joints(body::Side::Left);
  body::Vec3 resting{};  // where a pointed-at object stands: ahead of the first frame's body

  for (int64_t f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f);
    const double psi = heading0 + sway * std::sin(0.05 * t);
    body::Pose p = rest;
    p.set_rotation(0, body::mul(body::axis_angle_matrix({0, 0, 1}, psi),
                                body::axis_angle_matrix({1, 0, 0}, 0.05 * std::sin(0.1 * t))));
    p.set_rotation(right.shoulder,
                   body::axis_angle_matrix({1, 0, 0}, reach + swing * std::sin(rate * t + phase)));
    p.set_rotation(right.elbow, body::axis_angle_matrix({0, 0, 1}, 0.4 + 0.3 * std::sin(rate * t)));
    p.set_rotation(left.shoulder, body::axis_angle_matrix({1, 0, 0}, -swing * std::sin(rate * t + phase)));
    p.set_rotation(3, body::axis_angle_matrix({1, 0, 0}, 0.1 * std::sin(0.07 * t)));  // spine1 bends
    if (knee > 0)
      for (int j : {4, 5})
        p.set_rotation(j, body::axis_angle_matrix({-1, 0, 0}, knee * (0.5 + 0.5 * std::sin(0.2 * t))));
    const double fwd = speed * t;
    p.root = {rest.root[0] + x0 - std::sin(heading0) * fwd, rest.root[1] + y0 + std::cos(heading0) * fwd,
              rest.root[2] + 0.01 * std::sin(0.3 * t)};
    const body::WorldPose w = body::world_pose(model, p);

    for (int j = 0; j < kJ; ++j) {
      double aa[3];
      const body::Mat3 r = p.rotation(j);
      body::matrix_to_axis_angle(aa, r.data());
      append(s.pose, aa, 3);
    }
    append(s.trans, p.root.data(), 3);
    append(s.joints, w.joints.data(), kJ * 3);
    body::Mat3 obj_rot;
    body::Vec3 obj_pos;
    if (carry) {  // held below the right wrist, turning with it
      const body::Mat3 wr = w.rotation(body::kRightWrist);
      const body::Vec3 off = body::mat_vec(wr, {0, 0.04, -0.05});
      const body::Vec3 wrist = w.joint(body::kRightWrist);
      obj_pos = {wrist[0] + off[0], wrist[1] + off[1], wrist[2] + off[2]};
      obj_rot = body::mul(wr, body::axis_angle_matrix({1, 0, 0}, 0.3));
    } else {
      if (f == 0) {
        const body::Vec3 pelvis = w.joint(0);
        resting = {pelvis[0] - std::sin(psi) * 0.6, pelvis[1] + std::cos(psi) * 0.6, 0.75};
      }
      obj_pos = resting;
      obj_rot = body::axis_angle_matrix({0, 0, 1}, heading0);
    }
    append(s.object_rot, obj_rot.data(), 9);
    append(s.object_trans, obj_pos.data(), 3);
    for (int a = 0; a < kA; ++a) s.contacts.push_back(carry && a >= body::kAnchorsPerHand ? 1.f : 0.f);
    append(s.local_points, anchor_points.data(), kA * 3);
  }
  s.validate();
  return s;
}

void make_train_dataset(const std::string& dir, int n_train, int n_val, int64_t frames, uint64_t seed,
                        double knee) {
  std::filesystem::remove_all(dir);
  const body::BodyModel& model = builtin_body();
  data::Dataset d = data::Dataset::create(dir);
  const char* objects[] = {"mug", "bottle", "box"};
  for (int i = 0; i < n_train + n_val; ++i) {
    const bool val = i >= n_train;
    const std::string id = (val ? "val_" : "train_") + std::to_string(i);
    d.add(simple_sequence(model, id, objects[i % 3], i % 2 == 0, frames, seed + i, knee),
          val ? "val" : "train");
  }
  d.write_index();
}

data::Sequence sequence_from_motion(const MotionFixture& m, const std::string& id) {
  const int64_t F = m.frames;
  data::Sequence s;
  s.id = id;
  s.prompt = "A person lifts the mug.";
  s.object = "mug";
  s.action = "lift";
  s.hand = "right";
  s.table = kTable;
  std::vector<double> aa(F * kJ * 3);
  body::matrix_to_axis_angle<double>(nn::View<double>(aa.data(), {F * kJ, 3}),
                                     nn::CView<double>(m.local_rot.data(), {F * kJ, 3, 3}));
  auto f = [](const std::vector<double>& v) { return std::vector<float>(v.begin(), v.end()); };
  s.pose = f(aa);
  s.trans = f(m.trans);
  s.joints = f(m.joints);
  s.object_rot = f(m.object_rot);
  s.object_trans = f(m.object_trans);
  s.contacts = f(m.contacts);
  s.local_points = f(m.local_points);
  s.validate();
  return s;
}

}  // namespace hoidini::test
