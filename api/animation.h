// One human-object interaction as the exporters see it. Conventions (DESIGN.md 4): metres, Z up,
// 20 fps by default, column-convention rotations (v' = R v, row-major 3x3), the root translation is
// the pelvis world position, the object rotation maps its mesh file's frame to the world
// (v_world = R v + t).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace hoidini::api {

struct Animation {
  double fps = 20.0;
  int64_t frames = 0;
  std::vector<float> root_translation;  // [F, 3]
  std::vector<float> local_rotations;   // [F, 52, 3, 3] local joint rotations
  std::vector<float> joint_positions;   // [F, 52, 3] world positions (forward kinematics of the above)
  // The object; an empty translation means there is none.
  std::string object_name;                // library name or mesh file name: the JSON refers to the mesh by it
  // How the mesh file's coordinates became the object's frame (metres): its units and the factor
  // applied (a millimetre file: "millimetres", 0.001).
  std::string object_units = "metres";
  double object_scale = 1.0;
  std::vector<float> object_translation;  // [F, 3]
  std::vector<float> object_rotation;     // [F, 3, 3]
  // Contact pairs per frame and anchor (left hand's 30 first): on/off and the point on the object,
  // in the object's frame. Empty when unknown.
  std::vector<uint8_t> contact;       // [F, 60]
  std::vector<float> contact_points;  // [F, 60, 3]
  // The body model's vertex of each anchor ([60]; the GLB's body mesh keeps the body's vertex order),
  // so a viewer can show the anchors; empty when not known.
  std::vector<int32_t> anchor_vertices;

  bool has_object() const { return !object_translation.empty(); }
  bool has_contacts() const { return !contact.empty(); }
  // Sizes consistent with `frames`, values finite, rotations orthonormal; throws Error naming the field.
  void validate() const;
};

}  // namespace hoidini::api
