#include "data/demo_motion.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "body/ik.h"
#include "body/skeleton.h"
#include "geometry/scene.h"
#include "nn/check.h"

namespace hoidini::data {

using namespace body;
using namespace geometry;

namespace {

constexpr double kDeg = M_PI / 180;

// The hand's reach in the right-hand frame; the left hand mirrors it through x = 0.
constexpr double kObjectX = 0.17;              // object centre, to the side of the grasping hand (m)
constexpr double kObjectDepth = 0.09;          // object centre behind the table's near edge (m)
constexpr double kContactAzimuth = 20 * kDeg;  // where the palm meets the object, from the hand's side
constexpr double kSwivel = 25 * kDeg;
constexpr double kCollar = 0.3;
constexpr double kMaxHipHinge = 30 * kDeg, kMaxSpineBend = 22 * kDeg;
constexpr double kComfortableReach = 0.95;  // of the arm's length, between shoulder and wrist
constexpr double kMaxLook = 35 * kDeg;      // the head turns at most this far toward the object
constexpr double kFreeArmBack = 30 * kDeg;  // the other arm swings back as the body leans (at full lean)
constexpr double kApproachGap = 0.002;      // the palm stops this far from the object (m)
constexpr double kTopGraspBelow = 0.045;    // objects lower than this are taken from above (m)
constexpr double kLowestPalm = 0.05;        // the palm's centre above the table in a side grasp (m)
constexpr double kTableClearance = 0.006;   // the open hand above the table top (m)
// A handle points here, between the finger tips and the thumb of the grasping hand (from +x to +y).
constexpr double kProtrusionAzimuth = 240 * kDeg;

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

// Quintic smoothstep: zero velocity and acceleration at both ends.
double ease(double u) {
  return u * u * u * (u * (6 * u - 15) + 10);
}

// A right-side rotation turned into the left side's (mirrored through x = 0).
Mat3 mirrored(const Mat3& r) {
  Mat3 m = r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if ((i == 0) != (j == 0)) m[3 * i + j] = -m[3 * i + j];
  return m;
}
Vec3 sided(Side side, Vec3 v) {
  if (side == Side::Left) v[0] = -v[0];
  return v;
}
Side other(Side side) {
  return side == Side::Left ? Side::Right : Side::Left;
}
Mat3 rot(const Vec3& axis, double deg) {
  return axis_angle_matrix(axis, deg * kDeg);
}

const HandShape kRelaxedHand{{0.25, 0.35, 0.2}, {0.4, 0.2, 0.2}, 0};
const HandShape kOpenHand{{0.1, 0.1, 0.05}, {-0.4, 0.05, 0.05}, 0.5};

// Standing with the arms hanging, elbows and fingers relaxed: where the demo starts and ends.
Pose standing_pose(const BodyModel& model) {
  Pose p = rest_pose(model);
  const Mat3 shoulder = mul(rot({0, 1, 0}, 72), rot({0, 0, 1}, 6)), elbow = rot({0, 0, 1}, 12);
  for (Side s : {Side::Left, Side::Right}) {
    const ArmJoints aj = arm_joints(s);
    p.set_rotation(aj.shoulder, s == Side::Right ? shoulder : mirrored(shoulder));
    p.set_rotation(aj.elbow, s == Side::Right ? elbow : mirrored(elbow));
    set_hand_shape(model, p, s, kRelaxedHand);
  }
  return p;
}

void copy_hand(Pose& to, const Pose& from, Side side) {
  const int first = side == Side::Left ? kLeftHandFirstJoint : kRightHandFirstJoint;
  for (int j = first; j < first + kHandJoints; ++j) to.set_rotation(j, from.rotation(j));
}

struct Reach {
  const BodyModel& model;
  Side side;
  Pose standing;
  Mat3 free_arm;  // the other shoulder's world rotation when standing
  Mat3 hand;
  double arm_length;

  ArmTarget target(const Vec3& wrist) const {
    ArmTarget t;
    t.wrist = wrist;
    t.hand = hand;
    t.swivel = kSwivel;
    t.collar = kCollar;
    return t;
  }
  // Standing with the hips hinged and the spine bent toward `look` by `lean` (0..1 of their maxima),
  // the other arm hanging and swung back a little, clear of the table's edge.
  Pose leaning(double lean, const Vec3& look) const {
    Pose p = standing;
    hinge_hips(model, p, lean * kMaxHipHinge);
    lean_spine(model, p, look, lean * kMaxSpineBend, 0.35);
    const int free_shoulder = arm_joints(other(side)).shoulder;
    const Mat3 hanging = mul(axis_angle_matrix({-1, 0, 0}, lean * kFreeArmBack), free_arm);
    p.set_rotation(free_shoulder,
                   mul(transpose(world_pose(model, p).rotation(kParents[free_shoulder])), hanging));
    return p;
  }
  // Leaning, the arm on the wrist target, the eyes on `look`, the hand shaped as in `fingers`.
  Pose at(const Vec3& wrist, double lean, const Vec3& look, const Pose& fingers, double* error) const {
    Pose p = leaning(lean, look);
    const ArmResult r = solve_arm(model, p, side, target(wrist));
    if (error) *error = std::max(*error, r.position_error);
    look_at(model, p, look, 0.4, kMaxLook);
    copy_hand(p, fingers, side);
    return p;
  }
  // The least lean that brings the shoulder within a comfortable reach of the wrist target.
  double lean_for(const Vec3& wrist, const Vec3& look) const {
    for (int k = 0; k < 20; ++k) {
      const Vec3 shoulder = world_pose(model, leaning(0.05 * k, look)).joint(arm_joints(side).shoulder);
      if (norm(wrist - shoulder) <= kComfortableReach * arm_length) return 0.05 * k;
    }
    return 1.0;
  }
  // Joint-wise blend of two poses with the hips hinged by lean_now of the maximum, redone exactly so
  // the feet stay planted (a blended root would drift by a millimetre).
  Pose blend(const Pose& a, const Pose& b, double u, double lean_now) const {
    Pose p = interpolate(a, b, u);
    Pose hips = standing;
    hinge_hips(model, hips, lean_now * kMaxHipHinge);
    for (int j : {0, 1, 2}) p.set_rotation(j, hips.rotation(j));
    p.root = hips.root;
    return p;
  }
};

// The object's vertices within `half` of height z, seen from above: their bounding box's centre and
// the convex hull's edges.
struct Slab {
  Vec3 centre{};
  std::vector<std::array<double, 2>> hull;  // counter-clockwise
};
Slab slab(const std::vector<Vec3>& world, double z, double half) {
  std::vector<std::array<double, 2>> p;
  for (const Vec3& v : world)
    if (std::abs(v[2] - z) <= half) p.push_back({v[0], v[1]});
  HOI_CHECK(!p.empty(), "demo: the object has no vertices near height ", z);
  Slab s;
  std::array<double, 2> lo = p[0], hi = p[0];
  for (const auto& q : p)
    for (int c = 0; c < 2; ++c) lo[c] = std::min(lo[c], q[c]), hi[c] = std::max(hi[c], q[c]);
  s.centre = {0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), z};
  // Andrew's monotone chain.
  std::sort(p.begin(), p.end());
  auto turn = [](const auto& o, const auto& a, const auto& b) {
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
  };
  std::vector<std::array<double, 2>>& h = s.hull;
  for (int pass = 0; pass < 2; ++pass) {
    const size_t start = h.size();
    for (const auto& q : p) {
      while (h.size() >= start + 2 && turn(h[h.size() - 2], h.back(), q) <= 0) h.pop_back();
      h.push_back(q);
    }
    h.pop_back();
    std::reverse(p.begin(), p.end());
  }
  return s;
}

// Where the palm meets the object's side: the middle of the slab's hull edge whose outward normal
// is nearest the wanted azimuth (a flat face is met square on; a round one where wanted).
struct SideContact {
  Vec3 point{}, normal{};
};
SideContact side_contact(const Slab& s, double azimuth) {
  const Vec3 want{std::cos(azimuth), std::sin(azimuth), 0};
  SideContact best;
  double best_cos = -2;
  const size_t n = s.hull.size();
  for (size_t k = 0; k < n; ++k) {
    const auto& a = s.hull[k];
    const auto& b = s.hull[(k + 1) % n];
    const Vec3 normal = normalized(Vec3{b[1] - a[1], a[0] - b[0], 0});
    if (norm(normal) == 0 || dot(normal, want) <= best_cos) continue;
    best_cos = dot(normal, want);
    best = {{0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]), s.centre[2]}, normal};
  }
  HOI_CHECK(best_cos > -2, "demo: the object's cross-section at height ", s.centre[2], " is degenerate");
  return best;
}

// The direction (azimuth) in which a part sticks out of the object, e.g. a mug's handle: from the
// surface's area centroid to the middle of the bounding box, when they are more than 8 mm apart.
// NaN for an object without one.
double protrusion_azimuth(const Mesh& m) {
  const std::vector<double> area = face_areas(m);
  Vec3 centroid{0, 0, 0};
  double total = 0;
  for (int64_t f = 0; f < m.num_faces(); ++f) {
    const int32_t* t = m.face(f);
    centroid =
        centroid + (area[f] / 3) * (to_d(m.vertex(t[0])) + to_d(m.vertex(t[1])) + to_d(m.vertex(t[2])));
    total += area[f];
  }
  const Vec3 off = bounds(m).center() - (1 / total) * centroid;
  return std::hypot(off[0], off[1]) > 0.008 ? std::atan2(off[1], off[0]) : NAN;
}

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
  double yaw = options.object_yaw;
  if (const double a = protrusion_azimuth(object); !std::isnan(a))
    yaw += (side == Side::Right ? kProtrusionAzimuth : M_PI - kProtrusionAzimuth) - a;
  out.placement.rotation = axis_angle_matrix({0, 0, 1}, yaw);
  out.placement.translation = {spot[0], spot[1], top};
  std::vector<Vec3> world;
  double height = 0;
  for (int64_t v = 0; v < object.num_vertices(); ++v) {
    world.push_back(out.placement.to_world(to_d(object.vertex(v))));
    height = std::max(height, world.back()[2] - top);
  }
  HOI_CHECK(table.inside_footprint(out.placement.translation), "demo: the object's spot is off the table");

  // How the hand meets the object: from the side, palm toward the object's axis, thumb up; or from
  // above, palm down, when the object is too low to be held by its side.
  out.top_grasp = height < kTopGraspBelow;
  Vec3 palm, fingers, palm_start, pre_offset, look;
  if (out.top_grasp) {
    const Slab s = slab(world, top + height, height);
    palm = {0, 0, -1};
    fingers = sided(side, normalized(Vec3{-0.2, 1, 0}));
    palm_start = s.centre + Vec3{0, 0, 0.04};
    pre_offset = Vec3{0, 0, 0.07} + (-0.03) * fingers;
    look = s.centre;
  } else {
    const double z = top + std::min(std::max(0.5 * height, kLowestPalm), height - 0.01);
    const SideContact c =
        side_contact(slab(world, z, 0.01), side == Side::Right ? kContactAzimuth : M_PI - kContactAzimuth);
    palm = -1.0 * c.normal;
    // Along the surface, away from the body's side: the fingers wrap around the far side.
    fingers = side == Side::Right ? Vec3{-c.normal[1], c.normal[0], 0} : Vec3{c.normal[1], -c.normal[0], 0};
    palm_start = c.point + 0.03 * c.normal;
    pre_offset = 0.06 * c.normal + Vec3{0, 0, 0.05};
    look = {out.placement.translation[0], out.placement.translation[1], z};
  }
  const ArmJoints aj = arm_joints(side);
  const int palm_centre = model.anchors[palm_anchors(side)[4]];
  const Vec3 palm_offset = to_d(model.rest_vertices.data() + 3 * palm_centre) - rest_joint(model, aj.wrist);
  const Pose standing = standing_pose(model);
  const Reach reach{model,
                    side,
                    standing,
                    world_pose(model, standing).rotation(arm_joints(other(side)).shoulder),
                    hand_orientation(side, palm, fingers),
                    norm(rest_joint(model, aj.elbow) - rest_joint(model, aj.shoulder)) +
                        norm(rest_joint(model, aj.wrist) - rest_joint(model, aj.elbow))};

  // The grasp: the open hand moves in until it touches, then the fingers close on the object.
  Pose open = reach.standing;
  set_hand_shape(model, open, side, kOpenHand);
  const Vec3 wrist_start = palm_start - mat_vec(reach.hand, palm_offset);
  const double lean = reach.lean_for(wrist_start, look);
  Pose grasp_open = reach.at(wrist_start, lean, look, open, nullptr);
  ArmTarget target = reach.target(wrist_start);
  approach_object(model, grasp_open, side, target, palm, object_scene, out.placement, kApproachGap, 0.15);
  // The open hand's lowest point clear of the table top, so that every finger can curl (a few
  // rounds: the skin near the wrist follows the forearm too, so it rises by less than the wrist).
  const SkinSet hand_set(model, model.parts.at(hand_part(side)));
  for (int round = 0; round < 6; ++round) {
    double lowest = 1e9;
    for (const Vec3& v : skin_vertices(hand_set, world_pose(model, grasp_open)))
      lowest = std::min(lowest, v[2]);
    if (lowest >= top + kTableClearance - 5e-4) break;
    target.wrist[2] += top + kTableClearance - lowest;
    approach_object(model, grasp_open, side, target, palm, object_scene, out.placement, kApproachGap, 0.15);
  }
  const Vec3 wrist_grasp = target.wrist;
  grasp_open = reach.at(wrist_grasp, lean, look, open, &out.reach_error);
  Pose closed = grasp_open;
  GraspOptions grasp_options;
  grasp_options.obstacle = &table_scene;
  out.grasp = close_grasp(model, closed, side, object_scene, out.placement, grasp_options);

  const Vec3 wrist_pre = wrist_start + pre_offset, up{0, 0, options.lift};
  const double lean_up = reach.lean_for(wrist_grasp + up, look + up);
  const Pose pre = reach.at(wrist_pre, lean, look, open, &out.reach_error);
  const WorldPose at_grasp = world_pose(model, closed);
  // The object in the wrist's frame while it is held.
  const Mat3 wrist_rot = at_grasp.rotation(aj.wrist);
  const Mat3 held_rot = mul(transpose(wrist_rot), out.placement.rotation);
  const Vec3 held_pos = mat_vec(transpose(wrist_rot), out.placement.translation - at_grasp.joint(aj.wrist));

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
        p = reach.at((1 - u) * wrist_pre + u * wrist_grasp, lean, look, open, &out.reach_error);
        break;
      case kClose:
        p = grasp_open;
        copy_hand(p, interpolate(grasp_open, closed, u), side);
        break;
      case kLift:
        p = reach.at(wrist_grasp + u * up, (1 - u) * lean + u * lean_up, look + u * up, closed,
                     &out.reach_error);
        break;
      case kHoldUp:
        p = reach.at(wrist_grasp + up, lean_up, look + up, closed, &out.reach_error);
        break;
      case kLower:
        p = reach.at(wrist_grasp + (1 - u) * up, u * lean + (1 - u) * lean_up, look + (1 - u) * up, closed,
                     &out.reach_error);
        break;
      case kRelease:
        p = closed;
        copy_hand(p, interpolate(closed, grasp_open, u), side);
        break;
      case kRetreat:
        p = reach.at((1 - u) * wrist_grasp + u * wrist_pre, lean, look, open, &out.reach_error);
        break;
      default:
        p = reach.blend(pre, reach.standing, u, lean * (1 - u));
        break;
    }
    out.poses.push_back(p);
    ObjectPose o = out.placement;
    if (f > out.first_held && f < out.last_held) {
      const WorldPose w = world_pose(model, p);
      o.rotation = mul(w.rotation(aj.wrist), held_rot);
      o.translation = mat_vec(w.rotation(aj.wrist), held_pos) + w.joint(aj.wrist);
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
