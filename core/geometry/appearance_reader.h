// Reading an assimp scene (mesh_io.cpp's side): its mesh instances and its appearance (appearance.h).
#pragma once

#include <assimp/scene.h>

#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "geometry/appearance.h"

namespace hoidini::geometry {

// Every (mesh, world transform) pair of the node tree, depth first.
std::vector<std::pair<const aiMesh*, aiMatrix4x4>> scene_instances(const aiScene& scene);

struct AppearanceLimits {
  int64_t max_image_bytes = int64_t{32} << 20;  // each image
  int64_t max_images = 16;
};

// A texture file by the name the scene gives it (an OBJ's MTL `map_Kd`): its bytes, or nullopt when
// there is no such file or it is larger than `max_bytes` (then `why` says which).
using TextureFiles = std::function<std::optional<std::string>(const std::string& name, int64_t max_bytes, std::string& why)>;

// The scene's surfaces (each instance under its transform, triangles only), grouped into one part
// per image and one plain part. Images come from the file itself (glTF/GLB buffers, embedded data)
// or from `files`; a texture that is missing, too large or not PNG/JPEG leaves its surfaces plain and
// says why in `notes`. No usable image: an empty Appearance.
Appearance read_appearance(const aiScene& scene, const TextureFiles& files, const AppearanceLimits& limits,
                           std::vector<std::string>& notes);

}  // namespace hoidini::geometry
