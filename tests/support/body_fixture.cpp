#include "support/body_fixture.h"

#include <algorithm>
#include <vector>

#include "nn/rng.h"
#include "support/parity.h"

namespace hoidini::test {

body::BodyModel random_body_model(int64_t vertices, bool pose_dirs, uint64_t seed) {
  using body::kJoints;
  nn::Rng rng(seed);
  body::BodyModel m;
  m.name = "random";
  for (int j = 0; j < kJoints; ++j) {
    const int p = body::kParents[j];
    for (int c = 0; c < 3; ++c)
      m.rest_joints[j * 3 + c] =
          static_cast<float>((p < 0 ? 0.0 : m.rest_joints[p * 3 + c]) + 0.1 * rng.normal());
  }
  m.skin_offsets.push_back(0);
  for (int64_t v = 0; v < vertices; ++v) {
    const int home = static_cast<int>(rng.uniform_int(kJoints));
    for (int c = 0; c < 3; ++c)
      m.rest_vertices.push_back(static_cast<float>(m.rest_joints[home * 3 + c] + 0.05 * rng.normal()));
    std::vector<int> joints = {home};
    const int extra = static_cast<int>(rng.uniform_int(4));
    while (static_cast<int>(joints.size()) < 1 + extra) {
      const int j = static_cast<int>(rng.uniform_int(kJoints));
      if (std::find(joints.begin(), joints.end(), j) == joints.end()) joints.push_back(j);
    }
    std::vector<double> w(joints.size());
    double sum = 0;
    for (double& x : w) sum += (x = rng.uniform(0.1, 1.0));
    for (size_t k = 0; k < joints.size(); ++k) {
      m.skin_joints.push_back(joints[k]);
      m.skin_weights.push_back(static_cast<float>(w[k] / sum));
    }
    m.skin_offsets.push_back(static_cast<int32_t>(m.skin_joints.size()));
  }
  if (pose_dirs) {
    m.pose_dirs.resize(static_cast<size_t>(vertices * 3 * (kJoints - 1) * 9));
    for (float& x : m.pose_dirs) x = static_cast<float>(0.01 * rng.normal());
  }
  return m;
}

body::BodyModel read_twin_body(const nn::SafeTensorsFile& f) {
  body::BodyModel m;
  m.name = "twin";
  m.rest_vertices = read_tensor(f, "model.rest_vertices").data;
  const Tensor rj = read_tensor(f, "model.rest_joints"), w = read_tensor(f, "model.weights");
  std::copy(rj.data.begin(), rj.data.end(), m.rest_joints.begin());
  m.skin_offsets.push_back(0);
  for (int64_t v = 0; v < w.shape[0]; ++v) {
    for (int j = 0; j < body::kJoints; ++j)
      if (const float x = w.data[v * body::kJoints + j]; x != 0) {
        m.skin_joints.push_back(j);
        m.skin_weights.push_back(x);
      }
    m.skin_offsets.push_back(static_cast<int32_t>(m.skin_joints.size()));
  }
  if (f.find("model.pose_dirs")) m.pose_dirs = read_tensor(f, "model.pose_dirs").data;
  return m;
}

}  // namespace hoidini::test
