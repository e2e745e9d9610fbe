// How an object looks, beside the welded collision mesh that the method uses (mesh_io.h): the
// file's surfaces as they are, vertices split where the texture coordinates are, in the same object
// frame as that mesh (metres, Z up), and their base-colour images as the file's own PNG or JPEG
// bytes. Only the GLB of a result uses it (api/glb_writer.h), so a textured OBJ + MTL + image or a
// textured glTF/GLB keeps its texture there. A file without a usable texture has none (empty()).
// Read by appearance_reader.h.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hoidini::geometry {

struct TextureImage {
  std::string bytes;  // the encoded image
  std::string mime;   // "image/png" or "image/jpeg"
};

struct TexturedPart {
  std::vector<float> positions;  // [V, 3]
  std::vector<float> uv;         // [V, 2], glTF's convention (v down from the image's top); empty: none
  std::vector<int32_t> faces;    // [T, 3]
  int image = -1;                // into Appearance::images; -1: plain
};

struct Appearance {
  std::vector<TexturedPart> parts;
  std::vector<TextureImage> images;
  bool empty() const { return images.empty(); }
  // Applies p -> s * R p (R row-major 3x3) to every part, as the loader does to the collision mesh.
  void transform(const float* rotation, double scale);
};

}  // namespace hoidini::geometry
