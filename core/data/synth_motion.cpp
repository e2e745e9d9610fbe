#include "data/synth_motion.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <set>

#include "body/ik.h"
#include "body/skeleton.h"
#include "data/reach.h"
#include "geometry/scene.h"
#include "nn/check.h"
#include "nn/rng.h"

namespace hoidini::data {

using namespace body;
using namespace geometry;

namespace {

constexpr double kDeg = M_PI / 180;
constexpr int kMaxTries = 12;              // scenes drawn before giving up on an object
constexpr double kMaxReachError = 0.012;   // a held object's wrist this far off its target: redraw (m)
constexpr double kMaxGraspPenetration = 0.0015;
constexpr int kMinGraspContacts = 2;  // a flat object taken from above touches the palm and a finger
constexpr double kKeyResidual = 0.004;  // a key's wrist targets are reached this closely (m)
constexpr int kMaxKeySteps = 40;

constexpr std::array<const char*, 8> kActionNames = {"lift", "pass", "drink", "inspect",
                                                     "pour", "shake", "place", "carry"};

// The actions each library object takes part in (docs/synthetic_data.md). Everything can be lifted,
// moved, inspected; only containers are drunk from or poured; hands meet on upright objects in a
// pass; the carry needs an object wide enough for two palms.
const std::set<std::string>& fitting(Action a) {
  static const std::set<std::string> all = {"mug", "bottle", "box",   "ball",  "bowl",
                                            "can", "camera", "phone", "hammer", "wine_glass"};
  static const std::set<std::string> drink = {"mug", "bottle", "can", "wine_glass", "bowl"};
  static const std::set<std::string> pour = {"mug", "bottle", "can", "wine_glass", "bowl", "box"};
  static const std::set<std::string> shake = {"bottle", "can", "box", "ball", "phone", "mug", "camera"};
  static const std::set<std::string> pass = {"mug", "bottle", "box", "ball", "bowl", "can", "camera", "wine_glass"};
  static const std::set<std::string> carry = {"box", "bowl", "camera"};
  // Flat objects are taken from above; turned in front of the face they sweep through the forearm.
  static const std::set<std::string> inspect = {"mug", "bottle", "box", "ball", "bowl", "can", "camera", "wine_glass"};
  switch (a) {
    case Action::Drink:
      return drink;
    case Action::Pour:
      return pour;
    case Action::Shake:
      return shake;
    case Action::Pass:
      return pass;
    case Action::Carry:
      return carry;
    case Action::Inspect:
      return inspect;
    default:
      return all;
  }
}

// ---- the timeline ----------------------------------------------------------------------------------

// What one hand does in a frame: hang (from the standing pose) or put its wrist on a target.
struct Cue {
  bool active = false;
  double max_elbow_flexion = ArmTarget{}.max_elbow_flexion;
  Vec3 wrist{};
  Mat3 rot = kIdentity3;
  Pose fingers;  // its hand's joints are copied
};

// Everything a frame's pose and object follow from.
struct State {
  double lean = 0;
  Vec3 look{};
  std::array<Cue, 2> hand;  // left, right
  int holder = -1;          // the hand (0 left, 1 right) the object rides on; -1: at rest
  ObjectPose rest;          // the object's pose when no hand holds it
  std::array<uint8_t, 2> engaged{};
};

// A stretch of time: the state at eased progress u in [0, 1]. A blend stretch interpolates the
// poses of its two end states joint-wise (a free arm swinging in or out) instead of solving each frame.
struct Clip {
  double seconds = 0;
  std::function<State(double u)> state;
  bool blend = false;
};

int index_of(Side s) {
  return s == Side::Left ? 0 : 1;
}

// The timeline of clips and how its frames are made.
struct Generator {
  const BodyModel& model;
  std::array<Reach, 2> reaches;  // left, right
  Vec3 centre_local{};           // the object's bounding-box centre in its mesh frame
  std::vector<Clip> clips;

  Generator(const BodyModel& m, const Pose& standing, const Vec3& centre)
      : model(m), reaches{Reach(m, Side::Left, standing), Reach(m, Side::Right, standing)}, centre_local(centre) {}

  double duration() const {
    double t = 0;
    for (const Clip& c : clips) t += c.seconds;
    return t;
  }
  void add(double seconds, std::function<State(double)> state) { clips.push_back({seconds, std::move(state), false}); }
  void hold(double seconds, const State& s) { add(seconds, [s](double) { return s; }); }
  // From the pose of `a` to that of `b`, joint-wise; the object and contacts follow `a` until the end.
  void blend(double seconds, const State& a, const State& b) {
    clips.push_back({seconds, [a, b](double u) { return u < 1 ? a : b; }, true});
  }

  // The share of the full crouch in a state: the least its active hands' targets allow.
  double crouch_of(const State& s) const {
    double share = reaches[1].knees;
    for (int h = 0; h < 2; ++h)
      if (s.hand[h].active) share = std::min(share, reaches[h].crouch_for(s.hand[h].wrist));
    return share;
  }

  // The pose of a state at a time: the lean and sway, each active hand on its target, the eyes on the
  // look. The IK residual of hands on a resting object (reaching, closing, letting go) is folded into
  // *error: there it would part hand and object; a held object follows the wrist as posed.
  Pose compose(const State& s, double time, double* error) const {
    const bool one_hand = s.hand[0].active != s.hand[1].active;
    const Reach& lead = reaches[s.hand[0].active && one_hand ? 0 : 1];
    Pose p = lead.leaning(s.lean, s.look, time, one_hand, crouch_of(s));
    for (int h = 0; h < 2; ++h)
      if (s.hand[h].active) {
        const double e = reaches[h].place_hand(p, s.hand[h].wrist, s.hand[h].rot, s.hand[h].fingers,
                                                 s.hand[h].max_elbow_flexion);
        if (error && s.holder < 0) *error = std::max(*error, e);
      }
    look_at(model, p, s.look, 0.4, 35 * kDeg);
    return p;
  }

  // The frames at fps, standing still at the end up to min_frames; the held object rides on its
  // holder's wrist as posed (so an IK residual never separates hand and object).
  void render(SynthMotion& out, const std::array<std::shared_ptr<const GraspPlan>, 2>& plan, double fps,
              int64_t min_frames) const {
    const double total = duration();
    const int64_t frames = std::max<int64_t>(int64_t(std::floor(total * fps)) + 1, min_frames);
    std::vector<double> start(clips.size() + 1, 0);
    for (size_t c = 0; c < clips.size(); ++c) start[c + 1] = start[c] + clips[c].seconds;
    std::vector<std::pair<Pose, Pose>> ends(clips.size());  // a blend's poses at its two ends
    for (size_t c = 0; c < clips.size(); ++c)
      if (clips[c].blend)
        ends[c] = {compose(clips[c].state(0), start[c], nullptr), compose(clips[c].state(1), start[c + 1], nullptr)};
    for (int64_t f = 0; f < frames; ++f) {
      const double t = std::min(double(f) / fps, total);
      size_t c = 0;
      while (c + 1 < clips.size() && t >= start[c + 1]) ++c;
      const double u = ease(std::clamp((t - start[c]) / std::max(1e-9, clips[c].seconds), 0.0, 1.0));
      const State s = clips[c].state(u);
      Pose p;
      if (clips[c].blend) {
        const State a = clips[c].state(0), b = clips[c].state(1);
        p = reaches[1].blend(ends[c].first, ends[c].second, u, (1 - u) * a.lean + u * b.lean,
                             (1 - u) * crouch_of(a) + u * crouch_of(b));
      } else {
        p = compose(s, t, &out.reach_error);
      }
      ObjectPose o = s.rest;
      if (s.holder >= 0) {
        const WorldPose w = world_pose(model, p);
        const int wrist = arm_joints(s.holder == 0 ? Side::Left : Side::Right).wrist;
        o = plan[s.holder]->object_at(w.rotation(wrist), w.joint(wrist));
      }
      out.poses.push_back(p);
      out.object.push_back(o);
      out.engaged.push_back(s.engaged);
      out.held.push_back(s.holder >= 0);
    }
  }
};

// The object's pose with its bounding-box centre at `centre` and rotation `rot`.
ObjectPose centred(const Vec3& centre_local, const Vec3& centre, const Mat3& rot) {
  return {rot, centre - mat_vec(rot, centre_local)};
}

// A hand's wrist target that carries the object of `plan` to `object`.
Cue holding(const GraspPlan& plan, const ObjectPose& object) {
  Cue c;
  c.active = true;
  c.rot = mul(object.rotation, transpose(plan.held_rot));
  c.wrist = object.translation - mat_vec(c.rot, plan.held_pos);
  c.fingers = plan.closed;
  return c;
}
Cue on_target(const Vec3& wrist, const Mat3& rot, const Pose& fingers) {
  Cue c;
  c.active = true;
  c.wrist = wrist;
  c.rot = rot;
  c.fingers = fingers;
  return c;
}
Pose blend_fingers(const Pose& a, const Pose& b, Side side, double u) {
  Pose p = a;
  copy_hand(p, interpolate(a, b, u), side);
  return p;
}
Vec3 lerp(const Vec3& a, const Vec3& b, double u) {
  return (1 - u) * a + u * b;
}

// A key pose of the held object: its centre and rotation, the body's lean and where the eyes are.
struct Key {
  double seconds = 0;  // from the previous key
  Vec3 centre{};
  Mat3 rot = kIdentity3;
  Vec3 look{};
  double lean = -1;  // < 0: the least that reaches, found when the keys are added
  // Drinking needs the elbow bent further than the skin of the built-in body folds cleanly (ik.h);
  // a clip takes the larger limit of its two keys.
  double max_elbow_flexion = ArmTarget{}.max_elbow_flexion;
};
constexpr double kDrinkElbowFlexion = 2.6;  // 149 degrees
constexpr uint64_t kKneeStream =
    0x6b6e656573;  // "knees": the seed of the knee draw is the sequence's xor this

}  // namespace

const char* action_name(Action a) {
  return kActionNames[static_cast<int>(a)];
}

Action parse_action(const std::string& name) {
  for (Action a : kActions)
    if (name == action_name(a)) return a;
  std::string names;
  for (Action a : kActions) names += std::string(names.empty() ? "" : ", ") + action_name(a);
  throw Error("unknown action '" + name + "' (one of " + names + ")");
}

bool action_fits(Action action, const std::string& object) {
  return fitting(action).count(object) > 0;
}

std::string synth_prompt(Action action, const std::string& object, Side side, uint64_t phrasing) {
  std::string o = object;
  std::replace(o.begin(), o.end(), '_', ' ');
  const std::string h = side_name(side), k = side_name(other(side));
  std::vector<std::string> p;
  switch (action) {
    case Action::Lift:
      p = {"lift the " + o + " with the " + h + " hand", "pick up the " + o + " using the " + h +
           " hand and put it back down", "raise the " + o + " off the table with the " + h + " hand"};
      break;
    case Action::Pass:
      p = {"pass the " + o + " from the " + h + " hand to the " + k + " hand",
           "hand the " + o + " over from the " + h + " hand to the " + k + " hand",
           "pick up the " + o + " with the " + h + " hand and pass it to the " + k + " hand"};
      break;
    case Action::Drink:
      p = {"drink from the " + o + " with the " + h + " hand", "take a sip from the " + o + " using the " + h + " hand",
           "bring the " + o + " to the mouth with the " + h + " hand and drink"};
      break;
    case Action::Inspect:
      p = {"inspect the " + o + " held in the " + h + " hand",
           "pick up the " + o + " with the " + h + " hand and look at it closely",
           "examine the " + o + ", turning it in the " + h + " hand"};
      break;
    case Action::Pour:
      p = {"pour from the " + o + " with the " + h + " hand", "tilt the " + o + " to pour using the " + h + " hand",
           "pick up the " + o + " with the " + h + " hand and pour it out"};
      break;
    case Action::Shake:
      p = {"shake the " + o + " with the " + h + " hand", "pick up the " + o + " in the " + h + " hand and shake it",
           "give the " + o + " a shake using the " + h + " hand"};
      break;
    case Action::Place:
      p = {"move the " + o + " to another spot on the table with the " + h + " hand",
           "pick up the " + o + " with the " + h + " hand and place it elsewhere",
           "relocate the " + o + " across the table using the " + h + " hand"};
      break;
    case Action::Carry:
      p = {"carry the " + o + " with both hands", "lift the " + o + " using both hands and move it",
           "pick up the " + o + " with two hands and set it down elsewhere"};
      break;
  }
  return p[phrasing % p.size()];
}

namespace {

// One attempt at a scene and a motion; throws Error when a grasp cannot be planned.
SynthMotion attempt(const BodyModel& model, const Mesh& mesh, const Scene& object_scene, const SynthOptions& options,
                    nn::Rng& rng) {
  SynthMotion out;
  out.action = options.action;
  out.fps = options.fps;
  const bool carry = options.action == Action::Carry, pass = options.action == Action::Pass;
  const Side side = options.side ? *options.side : (rng.uniform() < 0.5 ? Side::Left : Side::Right);
  out.side = side;
  out.hand = carry || pass ? "both" : side_name(side);
  const double speed = rng.uniform(0.8, 1.25);  // every phase's duration is divided by it
  auto dur = [&](double lo, double hi) { return rng.uniform(lo, hi) / speed; };

  // The table: height, size, distance and a small yaw; the body stands at the origin facing +y.
  const double table_height = rng.uniform(0.70, 0.86), near = rng.uniform(0.33, 0.42);
  const double size_x = rng.uniform(0.9, 1.4), size_y = rng.uniform(0.55, 0.8);
  out.table = Table::rectangle({rng.uniform(-0.08, 0.08), near + 0.5 * size_y, table_height}, size_x, size_y,
                               rng.uniform(-4, 4) * kDeg);
  const Table& table = out.table;
  const Scene table_scene{table.mesh()};
  double near_edge = 1e9;
  for (const Vec3d& c : table.corners()) near_edge = std::min(near_edge, c[1]);
  // The object resting on the table at (x, y) with its base's centre there, turned by `rot`.
  double radius = 0;  // of the object's footprint about its base's centre
  for (int64_t v = 0; v < mesh.num_vertices(); ++v) radius = std::max(radius, double(std::hypot(mesh.vertex(v)[0], mesh.vertex(v)[1])));
  auto resting_centre = [&](double x, double y, const Mat3& rot, const Vec3& centre_local) {
    HOI_CHECK(table.edge_distance({x, y, table_height}) > radius + 0.015,
              "synth: the object's spot is too near the table's edge");
    const Vec3& c0 = table.corners()[0];
    const Vec3& n = table.normal();
    const double top = c0[2] - (n[0] * (x - c0[0]) + n[1] * (y - c0[1])) / n[2];
    return Vec3{x, y, top} + mat_vec(rot, centre_local);
  };

  // Body sway: a slow roll and pitch of the chest.
  const double sway_amp = rng.uniform(0.5, 2.0) * kDeg, sway_period = rng.uniform(2.5, 5.0);
  const double sway_phase = rng.uniform(0, 2 * M_PI);
  // How far this person bends the knees as they lean (of the full crouch, data/reach.cpp), drawn
  // from a stream of its own so that the rest of the sequence is that of straight legs.
  const double knees =
      options.knees > 0
          ? options.knees * nn::Rng(nn::splitmix64(options.seed ^ kKneeStream)).uniform(0.4, 1.6)
          : 0;
  Generator g(model, standing_pose(model), bounds(mesh).center());
  for (Reach& r : g.reaches) {
    r.knees = knees;
    r.sway = [=](double t) {
      const double w = 2 * M_PI * t / sway_period + sway_phase;
      return mul(axis_angle_matrix({0, 1, 0}, sway_amp * std::sin(w)),
                 axis_angle_matrix({1, 0, 0}, 0.5 * sway_amp * std::sin(0.7 * w)));
    };
  }
  const Vec3 cl = g.centre_local;

  // Where the object starts: on the grasping hand's side (centred for the carry).
  const double dir = side == Side::Right ? 1 : -1;  // toward the hand's side
  // Mostly on the hand's side, sometimes in the middle or a little across: the prompt, not only the
  // object's side, must say which hand takes it.
  const double sx = carry ? rng.uniform(-0.04, 0.04) : dir * rng.uniform(-0.04, 0.24);
  const double sy = near_edge + std::max(radius + 0.05, rng.uniform(0.07, 0.16));
  const double yaw = carry ? rng.uniform(-0.3, 0.3) : yaw_away_from_hand(mesh, side, rng.uniform(-0.5, 0.5));
  const Mat3 rot0 = axis_angle_matrix({0, 0, 1}, yaw);
  const Vec3 start_centre = resting_centre(sx, sy, rot0, cl);
  const ObjectPose start = centred(cl, start_centre, rot0);
  const Vec3 ahead{0, 1.5, 1.4};  // straight ahead at eye height

  // The grasps, per hand, and the object's rotation when each was planned.
  std::array<std::shared_ptr<const GraspPlan>, 2> plan;
  std::array<Mat3, 2> planned_rot{};
  auto add_plan = [&](const GraspPlan& p, const Mat3& object_rot) {
    const int n = int(p.grasp.contacts.anchors.size());
    out.min_grasp_contacts = plan[0] || plan[1] ? std::min(out.min_grasp_contacts, n) : n;
    out.grasp_penetration = std::max(out.grasp_penetration, p.grasp.penetration);
    plan[index_of(p.side)] = std::make_shared<const GraspPlan>(p);
    planned_rot[index_of(p.side)] = object_rot;
    return plan[index_of(p.side)];
  };
  GraspPlanOptions po;
  po.obstacle = &table_scene;
  po.base = start.translation[2];
  std::vector<std::shared_ptr<const GraspPlan>> grasping;  // the hands that take the object from the table
  if (carry) {
    po.swing_free_arm = false;
    for (Side s : {Side::Left, Side::Right}) {
      po.contact_azimuth = rng.uniform(-8, 8) * kDeg;
      grasping.push_back(add_plan(plan_grasp(g.reaches[index_of(s)], mesh, object_scene, start, po), rot0));
    }
  } else {
    grasping.push_back(add_plan(plan_grasp(g.reaches[index_of(side)], mesh, object_scene, start, po), rot0));
  }
  const GraspPlan& first = *grasping[0];
  double grasp_lean = 0;
  for (const auto& p : grasping) grasp_lean = std::max(grasp_lean, p->lean);

  // ---- stand, reach, approach, close ----
  State idle;
  idle.look = lerp(ahead, start_centre, rng.uniform(0.0, 0.5));
  idle.rest = start;
  State base = idle;
  base.lean = grasp_lean;
  base.look = first.look;
  State pre = base;
  for (const auto& p : grasping) pre.hand[index_of(p->side)] = on_target(p->wrist_pre, p->hand, p->open);
  g.hold(dur(0.3, 0.8), idle);
  g.blend(dur(0.9, 1.3), idle, pre);
  g.add(dur(0.4, 0.6), [=](double u) {
    State s = base;
    for (const auto& p : grasping)
      s.hand[index_of(p->side)] = on_target(lerp(p->wrist_pre, p->wrist_grasp, u), p->hand, p->open);
    return s;
  });
  g.add(dur(0.3, 0.45), [=](double u) {
    State s = base;
    for (const auto& p : grasping) {
      s.hand[index_of(p->side)] = on_target(p->wrist_grasp, p->hand, blend_fingers(p->open, p->closed, p->side, u));
      s.engaged[index_of(p->side)] = 1;
    }
    return s;
  });

  // ---- the manipulation: key poses of the held object ----
  std::vector<Key> keys;
  keys.push_back({0, start_centre, rot0, first.look, grasp_lean});
  // A key the holding hands can reach: an unreachable centre is moved along `give` (toward where the
  // object started, by default) in 1 cm steps until every arm's IK residual is under kKeyResidual.
  auto key = [&](double seconds, Vec3 centre, const Mat3& rot, const Vec3& look, Vec3 give = {0, 0, 0},
                 double max_elbow_flexion = ArmTarget{}.max_elbow_flexion, double min_lean = 0) {
    if (norm(give) == 0) give = start_centre - centre;
    give = normalized(give);
    for (int step = 0;; ++step) {
      State s;
      s.look = look;
      s.lean = min_lean;
      s.rest = centred(cl, centre, rot);
      for (const auto& p : grasping) {
        s.hand[index_of(p->side)] = holding(*p, s.rest);
        s.hand[index_of(p->side)].max_elbow_flexion = max_elbow_flexion;
        s.lean = std::max(s.lean, g.reaches[index_of(p->side)].lean_for(s.hand[index_of(p->side)].wrist, look));
      }
      double residual = 0;
      s.holder = -1;  // counted as if resting: every hand's residual
      g.compose(s, 0, &residual);
      if (residual <= kKeyResidual || step == kMaxKeySteps) {
        keys.push_back({seconds, centre, rot, look, s.lean, max_elbow_flexion});
        return;
      }
      centre = centre + 0.01 * give;
    }
  };
  auto jitter = [&](double s) { return Vec3{rng.uniform(-s, s), rng.uniform(-s, s), rng.uniform(-s, s)}; };
  // The face of the standing body, for the face-level keys: the head joint, the mouth ahead of it.
  const Vec3 head = world_pose(model, g.reaches[0].standing).joint(kHead);
  const double eye_z = head[2] + 0.03;
  auto up_by = [&](double h) { return start_centre + Vec3{0, 0, h}; };
  Vec3 final_centre = start_centre;  // where the object is put down
  Mat3 final_rot = rot0;
  // Lifted by h, moved over (x, y), turned by `turn` about z, and put down there.
  auto move_to = [&](double h, double x, double y, double turn) {
    final_rot = mul(axis_angle_matrix({0, 0, 1}, turn), rot0);
    final_centre = resting_centre(x, y, final_rot, cl);
    key(dur(0.6, 0.9), up_by(h), rot0, up_by(h));
    key(dur(0.7, 1.2), final_centre + Vec3{0, 0, h}, final_rot, final_centre);
    key(dur(0.6, 0.9), final_centre, final_rot, final_centre);
  };

  switch (options.action) {
    case Action::Lift: {
      const Vec3 up = up_by(rng.uniform(0.12, 0.3)) + Vec3{rng.uniform(-0.05, 0.05), rng.uniform(-0.08, 0.02), 0};
      key(dur(0.7, 1.1), up, rot0, up + jitter(0.05));
      key(dur(0.3, 1.0), up + jitter(0.015), rot0, up + jitter(0.05));
      key(dur(0.7, 1.1), start_centre, rot0, start_centre);
      break;
    }
    case Action::Place:
    case Action::Carry: {
      double tx = sx, ty = sy;
      for (int tries = 0; tries < 50 && std::hypot(tx - sx, ty - sy) < 0.12; ++tries) {
        tx = carry ? rng.uniform(-0.2, 0.2) : sx + dir * rng.uniform(-0.42, 0.1);
        ty = sy + rng.uniform(-0.05, 0.1);
      }
      move_to(rng.uniform(0.08, 0.2), tx, ty, rng.uniform(-0.35, 0.35));
      break;
    }
    case Action::Drink: {
      // The rim at the mouth, tilted toward the face.
      double top = 0;
      for (int64_t v = 0; v < mesh.num_vertices(); ++v) top = std::max(top, double(mesh.vertex(v)[2]));
      const Vec3 mouth = head + Vec3{dir * 0.02, 0.13 + rng.uniform(0.0, 0.03), -0.06};
      const Vec3 raised = up_by(0.25) + Vec3{-dir * 0.05, -0.1, 0};
      const Vec3 gaze{0, 0.3, 0};
      key(dur(0.7, 1.0), raised, rot0, raised);
      auto at_mouth = [&](double tilt) {
        const Mat3 r = mul(axis_angle_matrix({1, 0, 0}, tilt), rot0);
        return std::pair{mouth - mat_vec(r, Vec3{cl[0], cl[1], top} - cl), r};
      };
      // A tall bottle or glass tilts less: its foot would swing into the folded forearm.
      const double tilt = (top > 0.15 ? rng.uniform(10, 22) : rng.uniform(20, 40)) * kDeg;
      const auto [c1, r1] = at_mouth(0.35 * tilt);
      const auto [c2, r2] = at_mouth(tilt);
      // Too near the face for the arm, the cup stays a little forward and out, the head comes to it.
      // The chest leans a little toward the cup, as one leans to drink.
      const Vec3 forward{dir * 0.15, 1, -0.25};
      const double lean = rng.uniform(0.3, 0.5);
      key(dur(0.6, 0.9), c1, r1, mouth + gaze, forward, kDrinkElbowFlexion, lean);
      key(dur(0.6, 1.2), c2, r2, mouth + gaze, forward, kDrinkElbowFlexion, lean);
      key(dur(0.5, 0.8), c1, r1, mouth + gaze, forward, kDrinkElbowFlexion, lean);
      key(dur(0.7, 1.0), raised, rot0, raised);
      key(dur(0.6, 0.9), start_centre, rot0, start_centre);
      break;
    }
    case Action::Inspect: {
      const Vec3 front{dir * rng.uniform(0.0, 0.1), rng.uniform(0.4, 0.46), eye_z - rng.uniform(0.15, 0.3)};
      key(dur(0.9, 1.3), front, rot0, front);
      const int turns = 2 + int(rng.uniform_int(2));
      for (int t = 0; t < turns; ++t) {
        const Vec3 axis = t % 2 == 0 ? Vec3{0, 0, 1} : Vec3{rng.uniform(-1, 1), 0.2, rng.uniform(-0.5, 0.5)};
        const double angle = rng.uniform(35, 70) * kDeg * (rng.uniform() < 0.5 ? -1 : 1);
        const Vec3 c = front + jitter(0.03);
        key(dur(0.6, 1.0), c, mul(axis_angle_matrix(axis, angle), rot0), c);
      }
      key(dur(0.6, 0.9), front, rot0, front);
      key(dur(0.8, 1.1), start_centre, rot0, start_centre);
      break;
    }
    case Action::Pour: {
      // Tilted about the forward axis toward the body's midline, by more than 60 degrees.
      const Vec3 over = up_by(rng.uniform(0.15, 0.25)) + Vec3{-dir * rng.uniform(0.0, 0.1), rng.uniform(0, 0.08), 0};
      const Mat3 tilted = mul(axis_angle_matrix({0, 1, 0}, -dir * rng.uniform(65, 100) * kDeg), rot0);
      const Vec3 below = over - Vec3{0, 0, 0.2};
      key(dur(0.7, 1.0), over, rot0, over);
      key(dur(0.7, 1.0), over, tilted, below);
      key(dur(0.4, 1.0), over + jitter(0.01), tilted, below);
      key(dur(0.6, 0.9), over, rot0, over);
      key(dur(0.7, 1.0), start_centre, rot0, start_centre);
      break;
    }
    case Action::Shake: {
      const Vec3 held = up_by(rng.uniform(0.2, 0.35)) + Vec3{-dir * 0.05, -0.08, 0};
      key(dur(0.7, 1.0), held, rot0, held);
      const Vec3 axis = normalized(Vec3{rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), 1});
      const double amp = rng.uniform(0.03, 0.06), half = rng.uniform(0.1, 0.16);
      const int strokes = 5 + int(rng.uniform_int(5));
      for (int s = 0; s < strokes; ++s) {
        const double sign = s % 2 == 0 ? 1 : -1;
        key(half, held + (sign * amp) * axis, mul(axis_angle_matrix({1, 0, 0}, sign * 6 * kDeg), rot0), held);
      }
      key(half, held, rot0, held);
      key(dur(0.7, 1.0), start_centre, rot0, start_centre);
      break;
    }
    case Action::Pass: {
      const Vec3 handover{rng.uniform(-0.03, 0.03), rng.uniform(0.36, 0.44), eye_z - rng.uniform(0.4, 0.5)};
      key(dur(0.9, 1.3), handover, rot0, handover);
      break;
    }
  }

  // Each key is reached by one clip: the held object interpolated from the previous one, the hands
  // that hold it following.
  const int holder = index_of(carry ? Side::Right : side);
  auto key_state = [cl, holder](const std::vector<std::shared_ptr<const GraspPlan>>& hands, const Key& a,
                                const Key& b, double u) {
    State s;
    s.lean = (1 - u) * a.lean + u * b.lean;
    s.look = lerp(a.look, b.look, u);
    s.rest = centred(cl, lerp(a.centre, b.centre, u), slerp(a.rot, b.rot, u));
    for (const auto& p : hands) {
      s.hand[index_of(p->side)] = holding(*p, s.rest);
      s.hand[index_of(p->side)].max_elbow_flexion = std::max(a.max_elbow_flexion, b.max_elbow_flexion);
      s.engaged[index_of(p->side)] = 1;
    }
    s.holder = holder;
    return s;
  };
  for (size_t i = 1; i < keys.size(); ++i)
    g.add(keys[i].seconds,
          [=, a = keys[i - 1], b = keys[i]](double u) { return key_state(grasping, a, b, u); });
  State last = key_state(grasping, keys[keys.size() - 2], keys.back(), 1);
  std::vector<std::shared_ptr<const GraspPlan>> releasing = grasping;

  if (pass) {
    // The other hand takes the object where the first holds it, the first lets go and drops its arm,
    // the second puts the object down on its own side.
    const Side taker = other(side);
    const int ti = index_of(taker), gi = index_of(side);
    const double t_handover = g.duration();
    const WorldPose w = world_pose(model, g.compose(last, t_handover, nullptr));
    const ObjectPose at_handover = first.object_at(w.rotation(arm_joints(side).wrist), w.joint(arm_joints(side).wrist));
    GraspPlanOptions po2;
    po2.lean = last.lean;
    po2.swing_free_arm = false;
    po2.time = t_handover;
    po2.contact_azimuth = rng.uniform(15, 25) * kDeg;
    const auto take = add_plan(plan_grasp(g.reaches[ti], mesh, object_scene, at_handover, po2), at_handover.rotation);
    State hold = last;
    State taker_pre = hold;
    taker_pre.hand[ti] = on_target(take->wrist_pre, take->hand, take->open);
    g.blend(dur(0.8, 1.1), hold, taker_pre);
    g.add(dur(0.4, 0.6), [=](double u) {
      State s = taker_pre;
      s.hand[ti] = on_target(lerp(take->wrist_pre, take->wrist_grasp, u), take->hand, take->open);
      return s;
    });
    State both = taker_pre;
    both.hand[ti] = on_target(take->wrist_grasp, take->hand, take->closed);
    both.engaged[ti] = 1;
    g.add(dur(0.3, 0.45), [=](double u) {
      State s = both;
      s.hand[ti].fingers = blend_fingers(take->open, take->closed, taker, u);
      return s;
    });
    // The giver opens its hand and backs off; the object now rides on the taker's wrist.
    State given = both;
    given.holder = ti;
    g.add(dur(0.3, 0.45), [=](double u) {
      State s = given;
      s.hand[gi].fingers = blend_fingers(first.closed, first.open, side, u);
      return s;
    });
    State dropped = given;
    dropped.engaged[gi] = 0;
    dropped.hand[gi].fingers = first.open;
    const Vec3 from = given.hand[gi].wrist;
    dropped.hand[gi].wrist = from + mat_vec(mul(at_handover.rotation, transpose(rot0)), first.pre_offset);
    g.add(dur(0.35, 0.5), [=](double u) {
      State s = dropped;
      s.hand[gi].wrist = lerp(from, dropped.hand[gi].wrist, u);
      return s;
    });
    State hanging = dropped;
    hanging.hand[gi] = Cue{};
    g.blend(dur(0.8, 1.1), dropped, hanging);
    // Down on the taker's side of the table, by way of a point above it.
    final_rot = at_handover.rotation;
    final_centre = resting_centre(-dir * rng.uniform(0.12, 0.24), sy + rng.uniform(-0.04, 0.06), final_rot, cl);
    const Vec3 handover_centre = at_handover.to_world(cl);
    const Vec3 above = final_centre + Vec3{0, 0, rng.uniform(0.05, 0.12)};
    auto carried = [=](const Vec3& c, const Vec3& look) {
      State s = hanging;
      s.rest = centred(cl, c, final_rot);
      s.hand[ti] = holding(*take, s.rest);
      s.look = look;
      return s;
    };
    auto lean_at = [&](const Vec3& c) { return g.reaches[ti].lean_for(carried(c, c).hand[ti].wrist, c); };
    const double lean0 = hanging.lean, lean_above = lean_at(above), lean_end = lean_at(final_centre);
    g.add(dur(0.8, 1.2), [=](double u) {
      State s = carried(lerp(handover_centre, above, u), lerp(handover_centre, above, u));
      s.lean = (1 - u) * lean0 + u * lean_above;
      return s;
    });
    g.add(dur(0.6, 0.9), [=](double u) {
      State s = carried(lerp(above, final_centre, u), final_centre);
      s.lean = (1 - u) * lean_above + u * lean_end;
      return s;
    });
    last = carried(final_centre, final_centre);
    last.lean = lean_end;
    releasing = {take};
  }

  // ---- release, retreat, return ----
  const ObjectPose final_pose = centred(cl, final_centre, final_rot);
  State released = last;
  released.holder = -1;
  released.rest = final_pose;
  g.add(dur(0.3, 0.45), [=](double u) {
    State s = released;
    for (const auto& p : releasing) s.hand[index_of(p->side)].fingers = blend_fingers(p->closed, p->open, p->side, u);
    return s;
  });
  State retreated = released;
  retreated.engaged = {0, 0};
  for (const auto& p : releasing) {
    Cue& c = retreated.hand[index_of(p->side)];
    c.fingers = p->open;
    c.wrist = c.wrist + mat_vec(mul(final_rot, transpose(planned_rot[index_of(p->side)])), p->pre_offset);
  }
  g.add(dur(0.35, 0.5), [=](double u) {
    State s = retreated;
    for (int h = 0; h < 2; ++h) s.hand[h].wrist = lerp(released.hand[h].wrist, retreated.hand[h].wrist, u);
    return s;
  });
  State done = idle;
  done.rest = final_pose;
  done.look = lerp(ahead, final_centre, rng.uniform(0.0, 0.6));
  g.blend(dur(0.9, 1.3), retreated, done);
  g.hold(dur(0.3, 0.8), done);

  // ---- frames ----
  g.render(out, plan, options.fps, options.min_frames);
  return out;
}

}  // namespace

SynthMotion make_synth_motion(const BodyModel& model, const Mesh& mesh, const std::string& name,
                              const SynthOptions& options) {
  HOI_CHECK(options.fps > 0 && options.fps <= 240, "synth: fps must be in (0, 240], got ", options.fps);
  HOI_CHECK(action_fits(options.action, name), "synth: the ", action_name(options.action),
            " action does not fit the object '", name, "'");
  const Scene scene{mesh};
  std::string last_error;
  for (int attempt_no = 0; attempt_no < kMaxTries; ++attempt_no) {
    nn::Rng rng(nn::splitmix64(options.seed * 1315423911ull + uint64_t(attempt_no)));
    try {
      SynthMotion m = attempt(model, mesh, scene, options, rng);
      if (m.reach_error <= kMaxReachError && m.grasp_penetration <= kMaxGraspPenetration &&
          m.min_grasp_contacts >= kMinGraspContacts)
        return m;
      last_error = "reach error " + std::to_string(m.reach_error) + " m, grasp penetration " +
                   std::to_string(m.grasp_penetration) + " m, " + std::to_string(m.min_grasp_contacts) +
                   " grasp contacts";
    } catch (const Error& e) {
      last_error = e.what();
    }
  }
  throw Error("synth: no valid " + std::string(action_name(options.action)) + " scene for '" + name + "' in " +
              std::to_string(kMaxTries) + " tries (last: " + last_error + ")");
}

}  // namespace hoidini::data
