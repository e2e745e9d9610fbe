#include "data/demo_motion.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "body/ik.h"
#include "body/skeleton.h"
#include "data/reach.h"
#include "geometry/scene.h"
#include "nn/check.h"

namespace hoidini::data {

using namespace body;
using namespace geometry;

namespace {

// The hand's reach in the right-hand frame; the left hand mirrors it through x = 0.
constexpr double kObjectX = 0.17;      // object centre, to the side of the grasping hand (m)
constexpr double kObjectDepth = 0.09;  // object centre behind the table's near edge (m)

// Phase durations (s) at the default frame count.
enum Phase {
  kStand,
  kReach,
  kApproach,
  kClose,
  kLift,
  kHoldUp,
  kLower,
  kRelease,
  kRetreat,
  kReturn,
  kPhases
};
constexpr double kDuration[kPhases] = {0.3, 1.1, 0.45, 0.35, 0.85, 0.3, 0.85, 0.3, 0.4, 1.0};

}  // namespace

DemoMotion make_demo_motion(const BodyModel& model, const Mesh& object, const Table& table,
                            const DemoOptions& options) {
  HOI_CHECK(options.frames >= kDemoMinFrames && options.frames <= kDemoMaxFrames, "demo: frames must be in [",
            kDemoMinFrames, ", ", kDemoMaxFrames, "], got ", options.frames);
  HOI_CHECK(options.fps > 0 && options.fps <= 240, "demo: fps must be in (0, 240], got ", options.fps);
  HOI_CHECK(options.lift >= 0 && options.lift <= 0.4, "demo: lift must be in [0, 0.4] m, got ", options.lift);
  const Side side = options.side;
  const Scene object_scene{object};
  const Scene table_scene{table.mesh()};
  DemoMotion out;
  out.fps = options.fps;

  // Place the object on the table top in front of the hand.
  double near_edge = 1e9;
  for (const Vec3d& c : table.corners()) near_edge = std::min(near_edge, c[1]);
  const Vec3 spot = sided(side, {kObjectX, near_edge + kObjectDepth, 0});
  const Vec3& c0 = table.corners()[0];
  const Vec3& n = table.normal();
  const double top = c0[2] - (n[0] * (spot[0] - c0[0]) + n[1] * (spot[1] - c0[1])) / n[2];
  out.placement.rotation = axis_angle_matrix({0, 0, 1}, yaw_away_from_hand(object, side, options.object_yaw));
  out.placement.translation = {spot[0], spot[1], top};
  HOI_CHECK(table.inside_footprint(out.placement.translation), "demo: the object's spot is off the table");

  const Reach reach(model, side, standing_pose(model));
  GraspPlanOptions plan_options;
  plan_options.obstacle = &table_scene;
  plan_options.base = top;
  const GraspPlan plan = plan_grasp(reach, object, object_scene, out.placement, plan_options);
  out.top_grasp = plan.top_grasp;
  out.grasp = plan.grasp;
  const double lean = plan.lean;
  const Vec3& look = plan.look;
  const Mat3& hand = plan.hand;
  const Pose& open = plan.open;
  const Pose& closed = plan.closed;
  const Vec3& wrist_grasp = plan.wrist_grasp;
  const Vec3& wrist_pre = plan.wrist_pre;
  const Vec3 up{0, 0, options.lift};
  const double lean_up = reach.lean_for(wrist_grasp + up, look + up);
  out.reach_error = plan.reach_error;
  const Pose pre = reach.at(wrist_pre, hand, lean, look, open, &out.reach_error);

  // Phase boundaries in frames, the durations scaled to the frame count.
  std::array<int64_t, kPhases + 1> bound{};
  double total = 0;
  for (double d : kDuration) total += d;
  double acc = 0;
  for (int k = 0; k < kPhases; ++k) {
    bound[k] = std::llround(acc / total * double(options.frames - 1));
    acc += kDuration[k];
  }
  bound[kPhases] = options.frames - 1;
  out.first_held = bound[kLift];
  out.last_held = bound[kRelease];

  const int64_t nf = options.frames;
  const int wrist = arm_joints(side).wrist;
  out.poses.reserve(nf);
  for (int64_t f = 0; f < nf; ++f) {
    int k = 0;
    while (k + 1 < kPhases && f >= bound[k + 1]) ++k;
    const double u =
        ease(std::min(1.0, double(f - bound[k]) / double(std::max<int64_t>(1, bound[k + 1] - bound[k]))));
    Pose p;
    switch (k) {
      case kStand:
        p = reach.standing;
        break;
      case kReach:
        p = reach.blend(reach.standing, pre, u, u * lean);
        break;
      case kApproach:
        p = reach.at((1 - u) * wrist_pre + u * wrist_grasp, hand, lean, look, open, &out.reach_error);
        break;
      case kClose:
        p = open;
        copy_hand(p, interpolate(open, closed, u), side);
        break;
      case kLift:
        p = reach.at(wrist_grasp + u * up, hand, (1 - u) * lean + u * lean_up, look + u * up, closed,
                     &out.reach_error);
        break;
      case kHoldUp:
        p = reach.at(wrist_grasp + up, hand, lean_up, look + up, closed, &out.reach_error);
        break;
      case kLower:
        p = reach.at(wrist_grasp + (1 - u) * up, hand, u * lean + (1 - u) * lean_up, look + (1 - u) * up, closed,
                     &out.reach_error);
        break;
      case kRelease:
        p = closed;
        copy_hand(p, interpolate(closed, open, u), side);
        break;
      case kRetreat:
        p = reach.at((1 - u) * wrist_grasp + u * wrist_pre, hand, lean, look, open, &out.reach_error);
        break;
      default:
        p = reach.blend(pre, reach.standing, u, lean * (1 - u));
        break;
    }
    out.poses.push_back(p);
    ObjectPose o = out.placement;
    if (f > out.first_held && f < out.last_held) {
      const WorldPose w = world_pose(model, p);
      o = plan.object_at(w.rotation(wrist), w.joint(wrist));
    }
    out.object.push_back(o);
  }

  out.contact.assign(nf * kAnchors, 0);
  out.contact_points.assign(nf * kAnchors * 3, 0.f);
  for (int64_t f = out.first_held; f <= out.last_held; ++f)
    for (size_t i = 0; i < out.grasp.contacts.anchors.size(); ++i) {
      const int a = out.grasp.contacts.anchors[i];
      out.contact[f * kAnchors + a] = 1;
      for (int c = 0; c < 3; ++c)
        out.contact_points[(f * kAnchors + a) * 3 + c] = float(out.grasp.contacts.object_points[i][c]);
    }
  return out;
}

}  // namespace hoidini::data
