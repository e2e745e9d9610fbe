// Rigging of the built-in body: skin weights, contact anchors, vertex part sets and the
// penetration hand meshes, from the shape (joints, primitive ownership) and the rest mesh.
#pragma once

#include <string>

#include "body/body_model.h"
#include "body_gen/shape.h"
#include "body_gen/surface.h"

namespace hoidini::body_gen {

// The anchors of one hand, in order (spec 2.4 leaves the choice to the body): for the thumb, index,
// middle, ring and pinky in turn the pads of the three segments and the tip (20), then ten palm
// points (rows from the knuckles toward the wrist, each from the index side to the pinky side).
inline constexpr const char* kAnchorNames[body::kAnchorsPerHand] = {"thumb1",
                                                                    "thumb2",
                                                                    "thumb3",
                                                                    "thumb_tip",
                                                                    "index1",
                                                                    "index2",
                                                                    "index3",
                                                                    "index_tip",
                                                                    "middle1",
                                                                    "middle2",
                                                                    "middle3",
                                                                    "middle_tip",
                                                                    "ring1",
                                                                    "ring2",
                                                                    "ring3",
                                                                    "ring_tip",
                                                                    "pinky1",
                                                                    "pinky2",
                                                                    "pinky3",
                                                                    "pinky_tip",
                                                                    "palm_distal_index",
                                                                    "palm_distal_middle",
                                                                    "palm_distal_pinky",
                                                                    "palm_mid_index",
                                                                    "palm_mid_middle",
                                                                    "palm_mid_pinky",
                                                                    "palm_proximal_index",
                                                                    "palm_proximal_middle",
                                                                    "palm_proximal_pinky",
                                                                    "palm_heel"};

// Builds the model from the closed rest surface of the shape; the body is lowered (with its joints)
// so that its lowest vertex is on z = 0.
body::BodyModel rig_body(const BodyShape& shape, const TriMesh& mesh);

}  // namespace hoidini::body_gen
