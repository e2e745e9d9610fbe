#include "support/commands.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "body/kinematics.h"
#include "body/skinning.h"
#include "geometry/frames.h"
#include "glb_writer.h"
#include "nn/check.h"

namespace hoidini::test {

CommandResult run_command(const std::string& cmd) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  HOI_CHECK(p, "cannot run ", cmd);
  std::string out;
  std::array<char, 4096> buf;
  while (size_t n = fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
  return {WEXITSTATUS(pclose(p)), out};
}

CommandResult run_node(const std::string& script, const std::string& args) {
  return run_command(std::string("node ") + HOIDINI_JS_DIR + "/" + script + " " + args);
}

double three_js_skinning_error(const std::string& glb, const body::BodyModel& body,
                               const std::vector<double>& local_rot, const double root[3], double time_s,
                               const std::vector<int32_t>& ids) {
  // The body as the GLB skins it: its top-4 weights.
  body::BodyModel top4 = body;
  const api::SkinAttributes s = api::top4_skin(body);
  top4.skin_offsets.assign(1, 0);
  top4.skin_joints.clear();
  top4.skin_weights.clear();
  for (int64_t v = 0; v < body.num_vertices(); ++v) {
    for (int k = 0; k < 4; ++k)
      if (s.weights[4 * v + k] > 0) {
        top4.skin_joints.push_back(s.joints[4 * v + k]);
        top4.skin_weights.push_back(s.weights[4 * v + k]);
      }
    top4.skin_offsets.push_back(static_cast<int32_t>(top4.skin_joints.size()));
  }
  const int J = body::kJoints;
  const body::SkinSet set(top4, ids);
  const int64_t n = set.size();
  std::vector<double> global(J * 9), joints(J * 3), ours(n * 3);
  body::forward_kinematics<double>(
      nn::View<double>(global.data(), {1, J, 3, 3}), nn::View<double>(joints.data(), {1, J, 3}),
      nn::CView<double>(local_rot.data(), {1, J, 3, 3}), nn::CView<double>(root, {1, 3}),
      nn::CView<float>(body.rest_joints.data(), {J, 3}));
  nn::Arena arena(1 << 20);
  body::skin_forward<double>(nn::View<double>(ours.data(), {1, n, 3}), {}, set,
                             nn::CView<double>(global.data(), {1, J, 3, 3}),
                             nn::CView<double>(joints.data(), {1, J, 3}), {}, arena);
  std::string list;
  for (size_t i = 0; i < ids.size(); ++i) {
    if (i) list += ',';
    list += std::to_string(ids[i]);
  }
  const CommandResult r = run_node("skin_positions.mjs", glb + " " + std::to_string(time_s) + " " + list);
  HOI_CHECK(r.code == 0, "three.js check failed: ", r.out);
  const auto t = nlohmann::json::parse(r.out);
  HOI_CHECK(t["bones"] == J, "three.js sees ", t["bones"].dump(), " bones");
  const float* C = geometry::kGltfFrame;
  double worst = 0;
  for (int64_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      const double* v = ours.data() + 3 * i;
      const double gl = C[3 * c] * v[0] + C[3 * c + 1] * v[1] + C[3 * c + 2] * v[2];
      worst = std::max(worst, std::abs(gl - t["positions"][i][c].get<double>()));
    }
  return worst;
}

}  // namespace hoidini::test
