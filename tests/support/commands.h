// Running the real binaries and the pinned Node checks (tests/js) from the tests.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "body/body_model.h"

namespace hoidini::test {

struct CommandResult {
  int code;
  std::string out;  // stdout and stderr together
};
CommandResult run_command(const std::string& cmd);
// node tests/js/<script> <args>
CommandResult run_node(const std::string& script, const std::string& args);

// The worst distance (m) between the world positions three.js computes for `ids` when it plays
// `glb` at `time_s`, and our linear blend skinning of the same pose (local rotations [52, 9] and the
// pelvis translation, Z up) with the GLB's top-4 weights, moved into glTF's frame.
double three_js_skinning_error(const std::string& glb, const body::BodyModel& body,
                               const std::vector<double>& local_rot, const double root[3], double time_s,
                               const std::vector<int32_t>& ids);

}  // namespace hoidini::test
