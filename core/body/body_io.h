// A BodyModel in one safetensors file: the built-in body's committed asset, and a cache format for
// models computed at load time (a user's SMPL-X). Loading validates the model (BodyModel::validate).
//
// Tensors: rest_vertices f32 [V,3], faces i32 [F,3], rest_joints f32 [52,3], skin_offsets i32 [V+1],
// skin_joints i32 [K], skin_weights f32 [K], pose_dirs f32 [V*3, 459] (optional), anchors i32 [60],
// hand_{left,right}_{vertices,rim} i32 [n], hand_{left,right}_faces i32 [F,3], part_<name> i32 [n]
// (names as part_name). Metadata: format "hoidini-body", version "1", name, and any extra entries.
#pragma once

#include <map>
#include <string>

#include "body/body_model.h"

namespace hoidini::body {

void save_body_model(const BodyModel& m, const std::string& path,
                     const std::map<std::string, std::string>& extra_metadata = {});
BodyModel load_body_model(const std::string& path);
// The file's metadata (format, version, name and extras), without loading the model.
std::map<std::string, std::string> body_model_metadata(const std::string& path);

}  // namespace hoidini::body
