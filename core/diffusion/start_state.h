// The first prefix of a rollout (spec 8 "first prefix"): context_len frames of normalised features
// and the processor transform of the first of them (spec 3.4 tfms[start]; spec 16.2: the start
// frame's own transform, not frame 0's), with which the whole generated buffer is decoded.
//
// By default it is the canonical scene (DESIGN.md 4): the body standing still, arms hanging (the
// demo's standing pose), pelvis above the origin, facing +y; the object resting on the table in front
// of the right hand; no contacts. A request may move the table, the object and the start, or give the
// prefix itself (features, or a window of a data::Sequence).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "body/body_model.h"
#include "body/grasp.h"
#include "data/sequence.h"
#include "geometry/mesh.h"
#include "geometry/table.h"
#include "nn/tensor.h"
#include "repr/normalizer.h"

namespace hoidini::diffusion {

using nn::CView;
using nn::View;

// Where the body starts: pelvis above (x, y), turned by yaw (radians) about z; yaw 0 faces +y.
struct StartPose {
  double x = 0, y = 0, yaw = 0;
};

struct SceneSpec {
  geometry::Table table = geometry::Table::canonical();
  std::optional<body::ObjectPose> object;  // the mesh frame's pose; unset: default_object_pose
  StartPose start;
};

// The object resting on the table: the bounding box of the mesh turned by yaw about z centred on
// (x, y), its lowest vertex on the table's top. Throws Error when (x, y) is off the table.
body::ObjectPose object_on_table(const geometry::Mesh& mesh, const geometry::Table& table, double x, double y,
                                 double yaw);
// In front of the right hand: (0.17, 0.44) m in the start pose's frame (the demo's spot on the
// canonical table, 9 cm behind its near edge), turned with the body.
body::ObjectPose default_object_pose(const geometry::Mesh& mesh, const geometry::Table& table,
                                     const StartPose& start);

// The demo's standing pose (arms hanging, fingers relaxed) at the start pose.
body::Pose standing_pose(const body::BodyModel& model, const StartPose& start);

struct StartState {
  int64_t frames = 0;                  // context_len
  std::vector<float> features;         // [frames, 721] normalised
  std::array<float, 16> decode_tfm{};  // [4, 4] processor transform of the first frame
};

// The body standing still in the scene for `frames` (>= 3) frames with the object at its pose, no
// contact; each anchor's local point is its nearest object vertex in the mesh frame (as the GRAB
// data's are for every frame, spec 12.3). The static motion is encoded (repr::encode) and normalised.
StartState canonical_start(const body::BodyModel& model, const geometry::Mesh& object, const SceneSpec& scene,
                           const repr::Normalizer& normalizer, int64_t frames);

// A prefix given as normalised features [frames, 721] with its processor transform [4, 4]; checked
// (sizes, finite values, a rigid transform).
StartState start_from_features(CView<float> features, CView<float> decode_tfm);

// Frames [first, first + frames) of a sequence: the whole sequence is encoded (its ground and
// velocities are the sequence's own), the window cut out and normalised, and decode_tfm = tfms[first].
StartState start_from_sequence(const data::Sequence& seq, int64_t first, int64_t frames,
                               const repr::Normalizer& normalizer);

}  // namespace hoidini::diffusion
