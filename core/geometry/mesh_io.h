// Object meshes in and out. Reading goes through assimp and always ends in ONE welded triangle
// mesh in metres, Z up: every mesh of the scene under its node transforms, triangulated, identical
// positions merged, faces with a repeated vertex dropped (clean.h). Beside it, how the file looks
// (appearance.h: its surfaces with their texture coordinates and base-colour images, for the result's
// GLB); a missing or unusable texture is a note, not an error. Every failure is a one-line
// hoidini::Error naming the file.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "geometry/appearance.h"
#include "geometry/clean.h"
#include "geometry/mesh.h"

namespace hoidini::geometry {

// Guards against files too large to be a hand-held object (and against hostile uploads).
struct MeshLimits {
  int64_t max_vertices = 2'000'000;  // as assimp returns them (corners joined), summed over instances
  int64_t max_faces = 4'000'000;
  int64_t max_file_bytes = int64_t{512} << 20;
};

enum class Units { Auto, Metres, Centimetres, Millimetres };
const char* units_name(Units u);

struct MeshLoadOptions {
  MeshLimits limits;
  // Auto: metres when the bounding-box diagonal is in [1 cm, 3 m]; above 3 m, millimetres when
  // x0.001 lands it in [2 cm, 1 m], else centimetres when x0.01 does (millimetres first: the CAD and
  // scanner convention); anything else is an error. An explicit unit is applied, then the result
  // must still be in [1 cm, 3 m].
  Units units = Units::Auto;
  // glTF is Y up by its specification: rotate (x, y, z) -> (x, -z, y) so the object stands on Z.
  bool gltf_to_z_up = true;
};

struct LoadedMesh {
  Mesh mesh;
  std::string format;  // lower-case extension: obj, ply, stl, off, gltf, glb
  Units units = Units::Metres;
  double scale = 1.0;      // applied to the file's coordinates
  std::string units_note;  // empty when the file was plausible in metres; else what was assumed and why
  bool converted_y_up = false;
  int64_t source_meshes = 0;  // mesh instances merged
  CleanReport clean;
  Appearance appearance;                  // in the same frame as `mesh`; empty when not textured
  std::vector<std::string> appearance_notes;  // textures that could not be used, and why
};

// The formats accepted, by lower-case extension.
const std::vector<std::string>& mesh_formats();

LoadedMesh load_mesh(const std::string& path, const MeshLoadOptions& options = {});
// `format` is an extension from mesh_formats(). The files the mesh refers to (an OBJ's MTL and its
// texture images, a glTF's buffers) come only from `companions` (name -> bytes, matched by base
// name; sealed_files.h): nothing the data says is read from the filesystem. The limit on file bytes
// applies to the mesh and its companions together.
LoadedMesh load_mesh_from_memory(const void* data, size_t bytes, const std::string& format,
                                 const MeshLoadOptions& options = {},
                                 const std::map<std::string, std::string>& companions = {});

// Writes .ply (binary little-endian, float32 x y z, int32 vertex_indices) or .obj (text, shortest
// round-trip decimals); the same mesh always gives the same bytes. Throws Error on other extensions
// or I/O failure.
void write_mesh(const Mesh& m, const std::string& path);

}  // namespace hoidini::geometry
