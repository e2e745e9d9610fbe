#include "support/motion_fixture.h"

#include <cmath>
#include <numbers>

#include "body/kinematics.h"
#include "body/rotations.h"
#include "nn/rng.h"
#include "support/body_fixture.h"

namespace hoidini::test {

using body::kAnchors;
using body::kJoints;

repr::Motion<const double> MotionFixture::view() const {
  const int64_t f = frames;
  return {{local_rot.data(), {f, kJoints, 3, 3}}, {trans.data(), {f, 3}},
          {joints.data(), {f, kJoints, 3}},       {object_rot.data(), {f, 3, 3}},
          {object_trans.data(), {f, 3}},          {contacts.data(), {f, kAnchors}},
          {local_points.data(), {f, kAnchors, 3}}};
}

namespace {

// A smooth random signal: two sinusoids of random amplitude (up to `amp`), frequency and phase.
struct Wave {
  double a[2], w[2], p[2];
  Wave(nn::Rng& rng, double amp) {
    for (int k = 0; k < 2; ++k) {
      a[k] = rng.uniform(-amp, amp);
      w[k] = rng.uniform(0.03, 0.3);
      p[k] = rng.uniform(0, 2 * std::numbers::pi);
    }
  }
  double operator()(double t) const {
    return a[0] * std::sin(w[0] * t + p[0]) + a[1] * std::sin(w[1] * t + p[1]);
  }
};

}  // namespace

MotionFixture random_motion(int64_t frames, uint64_t seed) {
  nn::Rng rng(seed);
  MotionFixture m;
  m.frames = frames;
  m.rest_joints = random_body_model(0, false, seed).rest_joints;
  const auto n = static_cast<size_t>(frames);
  m.local_rot.resize(n * kJoints * 9);
  m.trans.resize(n * 3);
  m.joints.resize(n * kJoints * 3);
  m.object_rot.resize(n * 9);
  m.object_trans.resize(n * 3);
  m.contacts.resize(n * kAnchors);
  m.local_points.resize(n * kAnchors * 3);
  m.heading.resize(n);
  m.tilt.resize(n * 2);

  std::vector<Wave> joint_waves;
  for (int i = 0; i < (kJoints - 1) * 3; ++i) joint_waves.emplace_back(rng, 0.35);
  const Wave turn(rng, 0.3), beta(rng, 0.25), gamma(rng, 0.2), bob(rng, 0.03), stride(rng, 0.01);
  std::vector<Wave> object_waves;
  for (int i = 0; i < 6; ++i) object_waves.emplace_back(rng, 0.4);
  // Start facing near pi and turn steadily, so the heading wraps within a few frames.
  const double psi0 = 2.9, turn_rate = 0.07;
  double tau[2] = {rng.uniform(-1, 1), rng.uniform(-1, 1)};

  for (int64_t f = 0; f < frames; ++f) {
    const double t = static_cast<double>(f);
    const double psi = psi0 + turn_rate * t + turn(t);
    const double e[3] = {psi, beta(t), gamma(t)};
    m.heading[f] = std::remainder(psi, 2 * std::numbers::pi);
    m.tilt[f * 2] = e[1];
    m.tilt[f * 2 + 1] = e[2];
    double* lr = m.local_rot.data() + f * kJoints * 9;
    body::euler_to_matrix(lr, e, body::EulerOrder::ZYX);
    for (int j = 1; j < kJoints; ++j) {
      const double aa[3] = {joint_waves[(j - 1) * 3](t), joint_waves[(j - 1) * 3 + 1](t),
                            joint_waves[(j - 1) * 3 + 2](t)};
      body::axis_angle_to_matrix(lr + j * 9, aa);
    }
    m.trans[f * 3] = tau[0];
    m.trans[f * 3 + 1] = tau[1];
    m.trans[f * 3 + 2] = 0.95 + bob(t);
    // Walk forward (+y of the heading frame) with a varying stride.
    const double step = 0.04 + stride(t);
    tau[0] += -std::sin(psi) * step;
    tau[1] += std::cos(psi) * step;

    const double aa_obj[3] = {0.3 + object_waves[0](t) + 0.02 * t, -0.5 + object_waves[1](t),
                              1.0 + object_waves[2](t)};
    body::axis_angle_to_matrix(m.object_rot.data() + f * 9, aa_obj);
    m.object_trans[f * 3] = 0.4 + 0.01 * t + 0.2 * object_waves[3](t);
    m.object_trans[f * 3 + 1] = 0.3 + 0.2 * object_waves[4](t);
    m.object_trans[f * 3 + 2] = 0.8 + 0.2 * object_waves[5](t);
  }
  for (double& c : m.contacts) c = rng.uniform() < 0.3 ? 1.0 : 0.0;
  for (double& p : m.local_points) p = 0.1 * rng.normal();

  std::vector<double> global(m.local_rot.size());
  const nn::CView<float> rest(m.rest_joints.data(), {kJoints, 3});
  body::forward_kinematics<double>(
      {global.data(), {frames, kJoints, 3, 3}}, {m.joints.data(), {frames, kJoints, 3}},
      {m.local_rot.data(), {frames, kJoints, 3, 3}}, {m.trans.data(), {frames, 3}}, rest);
  return m;
}

}  // namespace hoidini::test
