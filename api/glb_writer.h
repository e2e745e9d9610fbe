// Binary glTF (GLB) of an interaction: the body as a skinned mesh (at most 4 influences per vertex,
// weights renormalised so float32 sums are exactly what the validator demands), one node per joint
// in skeleton.h's order animated by rotation channels (plus the pelvis translation), and the object
// as a mesh node animated by translation and rotation, at the animation's frame rate.
//
// glTF is Y up with +Z the model's front; our world is Z up with the body facing +y. The one change
// of frame (geometry/frames.h) is a rotation applied to the animated root (pelvis) and object
// transforms and to static meshes' nodes. The rest mesh and inverse bind matrices stay in the body's
// own frame.
// Pose blend shapes are not representable in glTF skinning: the GLB is linear blend skinning only.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "animation.h"
#include "body/body_model.h"
#include "geometry/appearance.h"
#include "geometry/frames.h"
#include "geometry/mesh.h"

namespace hoidini::api {

// A mesh of the scene that does not move (the table), in world coordinates.
struct StaticMesh {
  std::string name;
  geometry::Mesh mesh;
  std::array<double, 4> color{0.6, 0.45, 0.3, 1.0};
};

// The GLB bytes; object_mesh may be null (no object node). With a non-empty `object_look` (in the
// object mesh's frame), the object node shows that instead: its parts, textured with its images
// (embedded as they are, PNG or JPEG), the plain part in the object's colour.
std::vector<uint8_t> encode_glb(const body::BodyModel& body, const Animation& anim,
                                const geometry::Mesh* object_mesh,
                                const std::vector<StaticMesh>& statics = {},
                                const geometry::Appearance* object_look = nullptr);
// A GLB of static meshes alone (a library object for a viewer), in glTF's frame.
std::vector<uint8_t> encode_static_glb(const std::vector<StaticMesh>& statics);
// Writes encode_glb atomically (a temporary file renamed into place).
void write_glb(const std::string& path, const body::BodyModel& body, const Animation& anim,
               const geometry::Mesh* object_mesh, const std::vector<StaticMesh>& statics = {});

// The at most 4 strongest influences of every vertex as glTF JOINTS_0 / WEIGHTS_0: weights
// renormalised in double, the largest set to 1 - (float sum of the others), unused slots joint 0
// weight 0. Exposed for tests.
struct SkinAttributes {
  std::vector<uint8_t> joints;  // [V, 4]
  std::vector<float> weights;   // [V, 4]
};
SkinAttributes top4_skin(const body::BodyModel& body);

}  // namespace hoidini::api
