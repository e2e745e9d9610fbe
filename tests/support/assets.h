// The source tree's data for the tests (the binaries find theirs through api/data_paths.h): the
// built-in body, the object library, the embedded model.
#pragma once

#include <string>

#include "body/body_model.h"

namespace hoidini::test {

std::string source_dir();
std::string builtin_body_file();                 // assets/body/builtin_body.safetensors
std::string library_dir();                       // assets/objects
std::string library_mesh_file(const std::string& name);  // assets/objects/<name>.ply
std::string embedded_model_file();               // models/embedded.safetensors
// The built-in body, loaded once.
const body::BodyModel& builtin_body();

}  // namespace hoidini::test
