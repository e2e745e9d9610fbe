#include "geometry/appearance_reader.h"

#include <assimp/material.h>

#include <map>

#include "nn/check.h"

namespace hoidini::geometry {

namespace {

std::string image_mime(const std::string& b) {
  if (b.size() >= 8 && b.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0) return "image/png";
  if (b.size() >= 3 && static_cast<unsigned char>(b[0]) == 0xff && static_cast<unsigned char>(b[1]) == 0xd8 &&
      static_cast<unsigned char>(b[2]) == 0xff)
    return "image/jpeg";
  return "";
}

// The base-colour texture's reference of a material ("" when it has none).
std::string texture_reference(const aiMaterial& m) {
  aiString path;
  for (aiTextureType t : {aiTextureType_BASE_COLOR, aiTextureType_DIFFUSE})
    if (m.GetTextureCount(t) > 0 && m.GetTexture(t, 0, &path) == AI_SUCCESS && path.length > 0) return path.C_Str();
  return "";
}

// The encoded bytes of a texture reference, or "" with a note.
std::string texture_bytes(const aiScene& s, const std::string& ref, const TextureFiles& files,
                          const AppearanceLimits& limits, std::vector<std::string>& notes) {
  if (const aiTexture* t = s.GetEmbeddedTexture(ref.c_str())) {
    if (t->mHeight != 0) {  // raw texels: no encoder here, and glTF wants PNG or JPEG
      notes.push_back("texture '" + ref + "' is stored as raw texels; the object is shown plain");
      return "";
    }
    return std::string(reinterpret_cast<const char*>(t->pcData), t->mWidth);
  }
  std::string why;
  std::optional<std::string> bytes = ref[0] == '*' ? std::nullopt : files(ref, limits.max_image_bytes, why);
  if (!bytes) notes.push_back("texture '" + ref + "' " + (why.empty() ? "not found" : why) + "; the object is shown plain");
  return bytes ? std::move(*bytes) : "";
}

// Reads a texture into the appearance's images; its index, or -1 (with a note) when unusable.
int add_image(const aiScene& s, const std::string& ref, const TextureFiles& files, const AppearanceLimits& limits,
              Appearance& a, std::vector<std::string>& notes) {
  std::string bytes = texture_bytes(s, ref, files, limits, notes);
  if (bytes.empty()) return -1;
  const std::string mime = image_mime(bytes);
  if (mime.empty()) {
    notes.push_back("texture '" + ref + "' is neither PNG nor JPEG; the object is shown plain");
    return -1;
  }
  a.images.push_back({std::move(bytes), mime});
  return static_cast<int>(a.images.size()) - 1;
}

void append_instance(TexturedPart& part, const aiMesh& m, const aiMatrix4x4& world) {
  const int32_t base = static_cast<int32_t>(part.positions.size() / 3);
  const bool uv = part.image >= 0 && m.HasTextureCoords(0);
  for (unsigned v = 0; v < m.mNumVertices; ++v) {
    const aiVector3D p = world * m.mVertices[v];
    part.positions.insert(part.positions.end(), {p.x, p.y, p.z});
    if (uv) part.uv.insert(part.uv.end(), {m.mTextureCoords[0][v].x, 1.0f - m.mTextureCoords[0][v].y});
  }
  for (unsigned f = 0; f < m.mNumFaces; ++f)
    if (m.mFaces[f].mNumIndices == 3)
      for (unsigned k = 0; k < 3; ++k) part.faces.push_back(base + static_cast<int32_t>(m.mFaces[f].mIndices[k]));
}

}  // namespace

void Appearance::transform(const float* r, double scale) {
  for (TexturedPart& part : parts)
    for (size_t i = 0; i < part.positions.size(); i += 3) {
      const float x = part.positions[i], y = part.positions[i + 1], z = part.positions[i + 2];
      for (int k = 0; k < 3; ++k)
        part.positions[i + k] = static_cast<float>(scale * (r[3 * k] * x + r[3 * k + 1] * y + r[3 * k + 2] * z));
    }
}

std::vector<std::pair<const aiMesh*, aiMatrix4x4>> scene_instances(const aiScene& s) {
  std::vector<std::pair<const aiMesh*, aiMatrix4x4>> out;
  std::vector<std::pair<const aiNode*, aiMatrix4x4>> stack;
  if (s.mRootNode) stack.emplace_back(s.mRootNode, s.mRootNode->mTransformation);
  while (!stack.empty()) {
    const auto [node, world] = stack.back();
    stack.pop_back();
    for (unsigned i = 0; i < node->mNumMeshes; ++i)
      if (node->mMeshes[i] < s.mNumMeshes) out.emplace_back(s.mMeshes[node->mMeshes[i]], world);
    for (unsigned c = node->mNumChildren; c-- > 0;)
      stack.emplace_back(node->mChildren[c], world * node->mChildren[c]->mTransformation);
  }
  return out;
}

Appearance read_appearance(const aiScene& s, const TextureFiles& files, const AppearanceLimits& limits,
                           std::vector<std::string>& notes) {
  Appearance a;
  std::map<std::string, int> image_of;  // texture reference -> image (-1: unusable)
  std::map<int, size_t> part_of;         // image -> part: one part per image, one plain part
  for (const auto& [m, world] : scene_instances(s)) {
    const std::string ref = m->mMaterialIndex < s.mNumMaterials ? texture_reference(*s.mMaterials[m->mMaterialIndex]) : "";
    int image = -1;
    if (!ref.empty() && m->HasTextureCoords(0)) {
      auto [it, fresh] = image_of.emplace(ref, -1);
      if (fresh && int64_t(a.images.size()) < limits.max_images) it->second = add_image(s, ref, files, limits, a, notes);
      image = it->second;
    }
    auto [p, fresh] = part_of.emplace(image, a.parts.size());
    if (fresh) a.parts.emplace_back().image = image;
    append_instance(a.parts[p->second], *m, world);
  }
  if (a.images.empty()) a.parts.clear();
  return a;
}

}  // namespace hoidini::geometry
