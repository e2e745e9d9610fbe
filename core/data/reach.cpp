#include "data/reach.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "body/skeleton.h"
#include "nn/check.h"

namespace hoidini::data {

using namespace body;
using namespace geometry;

namespace {

constexpr double kDeg = M_PI / 180;

constexpr double kSwivel = 25 * kDeg;
constexpr double kCollar = 0.3;
constexpr double kMaxHipHinge = 30 * kDeg, kMaxSpineBend = 22 * kDeg;
// At full lean and a crouch share of 1 the pelvis drops 15 mm and goes 30 mm back on bent knees (the
// knee flexion 4 -> 23 degrees on the built-in body; docs/decisions.md "Soft knees"); the share fades
// out over the last 25 cm below the chest.
constexpr double kMaxCrouchDrop = 0.015, kMaxHipsBack = 0.03, kCrouchFadeHeight = 0.25;
constexpr double kComfortableReach = 0.95;  // of the arm's length, between shoulder and wrist
constexpr double kMaxLook = 35 * kDeg;      // the head turns at most this far toward the object
constexpr double kFreeArmBack = 30 * kDeg;  // the other arm swings back as the body leans (at full lean)
constexpr double kApproachGap = 0.002;      // the palm stops this far from the object (m)
constexpr double kTopGraspBelow = 0.045;    // objects lower than this are taken from above (m)
constexpr double kLowestPalm = 0.05;        // the palm's centre above the base in a side grasp (m)
constexpr double kTableClearance = 0.006;   // the open hand above the table top (m)
// A handle points here, between the finger tips and the thumb of the grasping hand (from +x to +y).
constexpr double kProtrusionAzimuth = 240 * kDeg;

Mat3 rot(const Vec3& axis, double deg) {
  return axis_angle_matrix(axis, deg * kDeg);
}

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
  HOI_CHECK(!p.empty(), "grasp: the object has no vertices near height ", z);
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
  HOI_CHECK(best_cos > -2, "grasp: the object's cross-section at height ", s.centre[2], " is degenerate");
  return best;
}

}  // namespace

double ease(double u) {
  return u * u * u * (u * (6 * u - 15) + 10);
}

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

const HandShape kRelaxedHand{{0.25, 0.35, 0.2}, {0.4, 0.2, 0.2}, 0};
const HandShape kOpenHand{{0.1, 0.1, 0.05}, {-0.4, 0.05, 0.05}, 0.5};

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

Reach::Reach(const BodyModel& m, Side s, const Pose& stand) : model(&m), side(s), standing(stand) {
  free_arm = world_pose(m, stand).rotation(arm_joints(other(s)).shoulder);
  const ArmJoints aj = arm_joints(s);
  chest_height = world_pose(m, stand).joint(kSpine3)[2];
  arm_length = norm(rest_joint(m, aj.elbow) - rest_joint(m, aj.shoulder)) +
               norm(rest_joint(m, aj.wrist) - rest_joint(m, aj.elbow));
}

ArmTarget Reach::target(const Vec3& wrist, const Mat3& hand) const {
  ArmTarget t;
  t.wrist = wrist;
  t.hand = hand;
  t.swivel = kSwivel;
  t.collar = kCollar;
  return t;
}

double Reach::crouch_for(const Vec3& wrist) const {
  return knees * std::clamp((chest_height - wrist[2]) / kCrouchFadeHeight, 0.0, 1.0);
}

Pose Reach::legs(double lean, double crouch_share) const {
  Pose p = standing;
  if (crouch_share > 0)
    crouch(*model, p, lean * crouch_share * kMaxCrouchDrop, lean * crouch_share * kMaxHipsBack);
  hinge_hips(*model, p, lean * kMaxHipHinge);
  return p;
}

Pose Reach::leaning(double lean, const Vec3& look, double time, bool swing_free_arm,
                    double crouch_share) const {
  Pose p = legs(lean, crouch_share);
  lean_spine(*model, p, look, lean * kMaxSpineBend, 0.35);
  if (sway) p.set_rotation(kSpine1, mul(p.rotation(kSpine1), sway(time)));
  if (swing_free_arm) {
    const int free_shoulder = arm_joints(other(side)).shoulder;
    const Mat3 hanging = mul(axis_angle_matrix({-1, 0, 0}, lean * kFreeArmBack), free_arm);
    p.set_rotation(free_shoulder, mul(transpose(world_pose(*model, p).rotation(kParents[free_shoulder])), hanging));
  }
  return p;
}

double Reach::place_hand(Pose& p, const Vec3& wrist, const Mat3& hand, const Pose& fingers,
                         double max_elbow_flexion) const {
  ArmTarget t = target(wrist, hand);
  t.max_elbow_flexion = max_elbow_flexion;
  const ArmResult r = solve_arm(*model, p, side, t);
  copy_hand(p, fingers, side);
  return r.position_error;
}

Pose Reach::at(const Vec3& wrist, const Mat3& hand, double lean, const Vec3& look, const Pose& fingers,
               double* error, double time) const {
  Pose p = leaning(lean, look, time);
  const double e = place_hand(p, wrist, hand, fingers);
  if (error) *error = std::max(*error, e);
  look_at(*model, p, look, 0.4, kMaxLook);
  return p;
}

double Reach::lean_for(const Vec3& wrist, const Vec3& look) const {
  const double crouch_share = crouch_for(wrist);
  for (int k = 0; k < 20; ++k) {
    const Vec3 shoulder =
        world_pose(*model, leaning(0.05 * k, look, 0, true, crouch_share)).joint(arm_joints(side).shoulder);
    if (norm(wrist - shoulder) <= kComfortableReach * arm_length) return 0.05 * k;
  }
  return 1.0;
}

Pose Reach::blend(const Pose& a, const Pose& b, double u, double lean_now, double crouch_now) const {
  Pose p = interpolate(a, b, u);
  const Pose planted = legs(lean_now, crouch_now);
  for (int j : {0, 1, 2, 4, 5, 7, 8}) p.set_rotation(j, planted.rotation(j));  // pelvis, hips, knees, ankles
  p.root = planted.root;
  return p;
}

ObjectPose GraspPlan::object_at(const Mat3& wrist_rot, const Vec3& wrist) const {
  return {mul(wrist_rot, held_rot), mat_vec(wrist_rot, held_pos) + wrist};
}

GraspPlan plan_grasp(const Reach& reach, const Mesh& object, const Scene& object_scene, const ObjectPose& pose,
                     const GraspPlanOptions& options) {
  const BodyModel& model = *reach.model;
  const Side side = reach.side;
  std::vector<Vec3> world;
  double bottom = 1e9, height = -1e9;
  for (int64_t v = 0; v < object.num_vertices(); ++v) {
    world.push_back(pose.to_world(to_d(object.vertex(v))));
    bottom = std::min(bottom, world.back()[2]);
    height = std::max(height, world.back()[2]);
  }
  height -= bottom;

  GraspPlan g;
  g.side = side;
  g.top_grasp = height < kTopGraspBelow;
  Vec3 fingers, palm_start;
  if (g.top_grasp) {
    const Slab s = slab(world, bottom + height, height);
    g.palm = {0, 0, -1};
    fingers = sided(side, normalized(Vec3{-0.2, 1, 0}));
    palm_start = s.centre + Vec3{0, 0, 0.04};
    g.pre_offset = Vec3{0, 0, 0.07} + (-0.03) * fingers;
    g.look = s.centre;
  } else {
    const double z = bottom + std::min(std::max(0.5 * height, kLowestPalm), height - 0.01);
    const double azimuth = side == Side::Right ? options.contact_azimuth : M_PI - options.contact_azimuth;
    const SideContact c = side_contact(slab(world, z, 0.01), azimuth);
    g.palm = -1.0 * c.normal;
    // Along the surface, away from the body's side: the fingers wrap around the far side.
    fingers = side == Side::Right ? Vec3{-c.normal[1], c.normal[0], 0} : Vec3{c.normal[1], -c.normal[0], 0};
    palm_start = c.point + 0.03 * c.normal;
    g.pre_offset = 0.06 * c.normal + Vec3{0, 0, 0.05};
    g.look = {pose.translation[0], pose.translation[1], z};
  }
  g.hand = hand_orientation(side, g.palm, fingers);
  const ArmJoints aj = arm_joints(side);
  const int palm_centre = model.anchors[palm_anchors(side)[4]];
  const Vec3 palm_offset = to_d(model.rest_vertices.data() + 3 * palm_centre) - rest_joint(model, aj.wrist);

  // The open hand moves in until it touches, then the fingers close on the object.
  Pose open = reach.standing;
  set_hand_shape(model, open, side, kOpenHand);
  const Vec3 wrist_start = palm_start - mat_vec(g.hand, palm_offset);
  g.wrist_pre = wrist_start + g.pre_offset;
  g.lean = options.lean >= 0 ? options.lean : reach.lean_for(wrist_start, g.look);
  auto posed = [&](const Vec3& wrist, const Pose& fingers_pose) {
    Pose p =
        reach.leaning(g.lean, g.look, options.time, options.swing_free_arm, reach.crouch_for(wrist_start));
    g.reach_error = reach.place_hand(p, wrist, g.hand, fingers_pose);
    look_at(model, p, g.look, 0.4, kMaxLook);
    return p;
  };
  Pose grasp_open = posed(wrist_start, open);
  ArmTarget target = reach.target(wrist_start, g.hand);
  approach_object(model, grasp_open, side, target, g.palm, object_scene, pose, kApproachGap, 0.15);
  // The open hand's lowest point clear of the base, so that every finger can curl (a few rounds: the
  // skin near the wrist follows the forearm too, so it rises by less than the wrist).
  const SkinSet hand_set(model, model.parts.at(hand_part(side)));
  for (int round = 0; round < 6; ++round) {
    double lowest = 1e9;
    for (const Vec3& v : skin_vertices(hand_set, world_pose(model, grasp_open))) lowest = std::min(lowest, v[2]);
    if (lowest >= options.base + kTableClearance - 5e-4) break;
    target.wrist[2] += options.base + kTableClearance - lowest;
    approach_object(model, grasp_open, side, target, g.palm, object_scene, pose, kApproachGap, 0.15);
  }
  g.wrist_grasp = target.wrist;
  g.open = posed(g.wrist_grasp, open);
  g.closed = g.open;
  GraspOptions grasp_options;
  grasp_options.obstacle = options.obstacle;
  g.grasp = close_grasp(model, g.closed, side, object_scene, pose, grasp_options);

  const WorldPose at_grasp = world_pose(model, g.closed);
  const Mat3 wrist_rot = at_grasp.rotation(aj.wrist);
  g.held_rot = mul(transpose(wrist_rot), pose.rotation);
  g.held_pos = mat_vec(transpose(wrist_rot), pose.translation - at_grasp.joint(aj.wrist));
  return g;
}

double protrusion_azimuth(const Mesh& m) {
  const std::vector<double> area = face_areas(m);
  Vec3 centroid{0, 0, 0};
  double total = 0;
  for (int64_t f = 0; f < m.num_faces(); ++f) {
    const int32_t* t = m.face(f);
    centroid = centroid + (area[f] / 3) * (to_d(m.vertex(t[0])) + to_d(m.vertex(t[1])) + to_d(m.vertex(t[2])));
    total += area[f];
  }
  const Vec3 off = bounds(m).center() - (1 / total) * centroid;
  return std::hypot(off[0], off[1]) > 0.008 ? std::atan2(off[1], off[0]) : NAN;
}

double yaw_away_from_hand(const Mesh& m, Side side, double extra) {
  const double a = protrusion_azimuth(m);
  if (std::isnan(a)) return extra;
  return extra + (side == Side::Right ? kProtrusionAzimuth : M_PI - kProtrusionAzimuth) - a;
}

}  // namespace hoidini::data
