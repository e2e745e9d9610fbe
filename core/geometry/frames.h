// glTF's frame (Y up, +Z the asset's front) and ours (Z up, the body facing +y, DESIGN.md 4) are
// related by (x, y, z) -> (-x, z, y). That rotation is its own inverse, so the one matrix converts
// both ways: meshes read from glTF files and everything we write as GLB.
#pragma once

namespace hoidini::geometry {

inline constexpr float kGltfFrame[9] = {-1, 0, 0, 0, 0, 1, 0, 1, 0};  // row-major

}  // namespace hoidini::geometry
