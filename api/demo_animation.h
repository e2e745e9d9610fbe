// `hoidini demo-animation`: the scripted reach-grasp-lift-place interaction of data/demo_motion.h
// for a library object in the canonical scene, exported as GLB (body, object, table) and, on
// request, as the animation JSON (docs/animation-json.md) with the demo's own quality figures.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "animation.h"
#include "body/body_model.h"
#include "data/demo_motion.h"
#include "geometry/table.h"
#include "object_library.h"

namespace hoidini::api {

struct DemoRequest {
  std::string object;     // a library object's name
  std::string glb_path;   // required
  std::string json_path;  // optional
  data::DemoOptions options;
};

// The motion as exported: frames, poses, joint positions, the object's track and the contacts.
Animation demo_to_animation(const body::BodyModel& body, const data::DemoMotion& motion,
                            const std::string& object_name);

// Measured on the motion: the lift (mm), where the object ends against where it started (mm), the
// grasp's contacts, the hand's penetration of the object, the body's of the table top, the feet's
// drift, the arm IK's residual.
nlohmann::json demo_metrics(const body::BodyModel& body, const data::DemoMotion& motion,
                            const geometry::Table& table);

// Checks the request, makes the motion and writes the files (each atomically; on failure neither is
// left behind). Returns the metrics. Throws Error with a one-line message.
nlohmann::json run_demo_animation(const DemoRequest& request, const body::BodyModel& body,
                                  const ObjectLibrary& objects);

}  // namespace hoidini::api
