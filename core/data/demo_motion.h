// A scripted interaction without any learned model: the body reaches for an object resting on the
// table, grasps it (grasp closing), lifts it, puts it back where it was, lets go and returns to
// rest, built from the inverse kinematics of body/ik.h and body/grasp.h. It shows the pipeline's
// outputs (GLB, animation JSON) end to end and is the template of the synthetic data generator.
#pragma once

#include <cstdint>
#include <vector>

#include "body/body_model.h"
#include "body/grasp.h"
#include "body/pose.h"
#include "geometry/mesh.h"
#include "geometry/table.h"

namespace hoidini::data {

struct DemoOptions {
  body::Side side = body::Side::Right;
  int64_t frames = 118;  // ~5.9 s at 20 fps; the phases keep their proportions at any count
  double fps = 20;
  double lift = 0.21;  // how far the object is raised (m)
  // Turn of the object about z before it is placed (radians), after a handle (a part sticking out)
  // has been turned away from the hand.
  double object_yaw = 0;
};
inline constexpr int64_t kDemoMinFrames = 40, kDemoMaxFrames = 2000;

struct DemoMotion {
  double fps = 20;
  std::vector<body::Pose> poses;         // one per frame
  std::vector<body::ObjectPose> object;  // one per frame
  std::vector<uint8_t> contact;          // [F, 60]: the grasp's anchors while the object is held
  std::vector<float> contact_points;     // [F, 60, 3], object frame
  body::ObjectPose placement;            // where the object rests, at the start and the end
  body::GraspResult grasp;
  bool top_grasp = false;                 // from above (flat objects) rather than from the side
  int64_t first_held = 0, last_held = 0;  // frames carrying the object
  double reach_error = 0;                 // largest arm IK residual over the frames (m)

  int64_t frames() const { return static_cast<int64_t>(poses.size()); }
};

// The object mesh is in its file's frame (base at z = 0, as the library's objects are); it is
// placed on the table in front of the hand of options.side. Throws Error on options out of range.
DemoMotion make_demo_motion(const body::BodyModel& model, const geometry::Mesh& object,
                            const geometry::Table& table, const DemoOptions& options);

}  // namespace hoidini::data
