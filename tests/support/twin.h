// Runs a PyTorch twin from tests/reference with Debian's /usr/bin/python3 and returns the
// safetensors file it wrote (parameters, inputs, outputs and gradients under named prefixes).
#pragma once

#include <string>
#include <vector>

#include "nn/safetensors.h"

namespace hoidini::test {

// Runs `script args... --out <work_dir>/<tag>.safetensors`; throws with the script's output on failure.
nn::SafeTensorsFile run_twin(const std::string& script, const std::vector<std::string>& args,
                             const std::string& tag);

// A fresh directory under the test's working directory (the build tree under ctest).
std::string work_dir(const std::string& name);

}  // namespace hoidini::test
