// The vertex positions of a PLY file in the file's own order (ascii or binary, either byte order).
//
// Meshes are loaded with assimp (geometry/mesh_io.h), which renumbers vertices; GRAB names its
// tabletop corners by vertex id in table.ply (spec 11.1), so those ids need the file's order.
#pragma once

#include <string>
#include <vector>

namespace hoidini::io {

// [V, 3] positions from the "vertex" element's x, y, z; other elements and properties are skipped.
// A malformed or truncated file raises hoidini::Error naming it.
std::vector<float> read_ply_vertices(const std::string& path);

}  // namespace hoidini::io
