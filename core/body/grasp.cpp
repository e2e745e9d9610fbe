#include "body/grasp.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "body/skeleton.h"
#include "geometry/mesh.h"

namespace hoidini::body {

using namespace geometry;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Joint offsets within a hand (skeleton.h: index, middle, pinky, ring, thumb) in anchor order.
constexpr int kJointOffset[kFingers] = {12, 0, 3, 9, 6};

int hand_first_joint(Side side) {
  return side == Side::Left ? kLeftHandFirstJoint : kRightHandFirstJoint;
}
int hand_first_anchor(Side side) {
  return side == Side::Left ? 0 : kAnchorsPerHand;
}
Vec3 normal_at(const std::vector<float>& normals, int v) {
  return {normals[3 * v], normals[3 * v + 1], normals[3 * v + 2]};
}
Vec3 unit_cross(const Vec3& a, const Vec3& b) {
  return normalized(cross(a, b));
}

double signed_distance(const Scene& object, const ObjectPose& pose, const Vec3& world) {
  return object.signed_distance(to_f(pose.to_object(world)));
}

}  // namespace

const char* finger_name(int finger) {
  static const char* const kNames[kFingers] = {"thumb", "index", "middle", "ring", "pinky"};
  return kNames[finger];
}

std::array<int, 3> finger_joints(Side side, int finger) {
  const int j = hand_first_joint(side) + kJointOffset[finger];
  return {j, j + 1, j + 2};
}

std::array<int, 4> finger_anchors(Side side, int finger) {
  const int a = hand_first_anchor(side) + 4 * finger;
  return {a, a + 1, a + 2, a + 3};
}

std::array<int, 10> palm_anchors(Side side) {
  std::array<int, 10> a;
  for (int k = 0; k < 10; ++k) a[k] = hand_first_anchor(side) + 20 + k;
  return a;
}

Vec3 ObjectPose::to_world(const Vec3& v) const {
  return mat_vec(rotation, v) + translation;
}
Vec3 ObjectPose::to_object(const Vec3& p) const {
  return mat_vec(transpose(rotation), p - translation);
}

HandAxes hand_axes(const BodyModel& model, Side side) {
  const Mesh rest{model.rest_vertices, model.faces};
  const std::vector<float> normals = vertex_normals(rest);
  auto mean_normal = [&](const auto& anchors) {
    Vec3 n{0, 0, 0};
    for (int a : anchors) n = n + normal_at(normals, model.anchors[a]);
    return normalized(n);
  };
  // One vertex's normal is noisy (the mesh is coarse): the fingers bend toward the palm's mean
  // normal, the thumb toward its pads' mean normal.
  const Vec3 palm = mean_normal(palm_anchors(side));
  HandAxes axes;
  for (int f = 0; f < kFingers; ++f) {
    const std::array<int, 3> j = finger_joints(side, f);
    const Vec3 pad = f == kThumb ? mean_normal(finger_anchors(side, f)) : palm;
    for (int s = 0; s < 3; ++s) {
      // The last segment continues the middle one's direction.
      const Vec3 bone = s < 2 ? rest_joint(model, j[s + 1]) - rest_joint(model, j[s])
                              : rest_joint(model, j[2]) - rest_joint(model, j[1]);
      axes.flexion[f][s] = unit_cross(bone, pad);
    }
  }
  const Vec3 across =
      rest_joint(model, finger_joints(side, kIndex)[0]) - rest_joint(model, finger_joints(side, kPinky)[0]);
  axes.flexion[kThumb][0] = unit_cross(across, palm);
  const std::array<int, 3> thumb = finger_joints(side, kThumb);
  axes.thumb_abduction = unit_cross(
      rest_joint(model, finger_joints(side, kMiddle)[0]) - rest_joint(model, arm_joints(side).wrist),
      rest_joint(model, thumb[1]) - rest_joint(model, thumb[0]));
  return axes;
}

void set_hand_shape(const BodyModel& model, Pose& pose, Side side, const HandShape& shape) {
  const HandAxes axes = hand_axes(model, side);
  for (int f = 0; f < kFingers; ++f) {
    const std::array<int, 3> j = finger_joints(side, f);
    const std::array<double, 3>& flex = f == kThumb ? shape.thumb : shape.fingers;
    for (int s = 0; s < 3; ++s) {
      Mat3 r = axis_angle_matrix(axes.flexion[f][s], flex[s]);
      if (f == kThumb && s == 0) r = mul(r, axis_angle_matrix(axes.thumb_abduction, shape.thumb_abduction));
      pose.set_rotation(j[s], r);
    }
  }
}

GraspResult close_grasp(const BodyModel& model, Pose& pose, Side side, const Scene& object,
                        const ObjectPose& object_pose, const GraspOptions& options) {
  const HandAxes axes = hand_axes(model, side);
  GraspResult result;
  for (int f = 0; f < kFingers; ++f) {
    const std::array<int, 3> j = finger_joints(side, f);
    // Every vertex the finger moves (the palm's near the knuckles too), by the most distal segment
    // that moves it: when it touches, that segment and those before it stop.
    std::vector<int32_t> ids;
    std::vector<int> link;
    for (int32_t v : model.parts.at(hand_part(side))) {
      int last = -1;
      for (int32_t k = model.skin_offsets[v]; k < model.skin_offsets[v + 1]; ++k)
        for (int s = 0; s < 3; ++s)
          if (model.skin_joints[k] == j[s]) last = std::max(last, s);
      if (last >= 0) ids.push_back(v), link.push_back(last);
    }
    const SkinSet set(model, ids);
    const std::array<Mat3, 3> start = {pose.rotation(j[0]), pose.rotation(j[1]), pose.rotation(j[2])};
    const std::array<double, 3>& limit = f == kThumb ? options.max_thumb_flexion : options.max_flexion;
    auto posed = [&](const std::array<double, 3>& flex) {
      Pose p = pose;
      for (int s = 0; s < 3; ++s)
        p.set_rotation(j[s], mul(start[s], axis_angle_matrix(axes.flexion[f][s], flex[s])));
      return p;
    };
    auto clearance = [&](const std::array<double, 3>& flex) {
      const std::vector<Vec3> v = skin_vertices(set, world_pose(model, posed(flex)));
      std::array<double, 3> c = {kInf, kInf, kInf};
      for (size_t k = 0; k < v.size(); ++k) {
        double d = signed_distance(object, object_pose, v[k]);
        if (options.obstacle) d = std::min(d, double(options.obstacle->signed_distance(to_f(v[k]))));
        c[link[k]] = std::min(c[link[k]], d);
      }
      return c;
    };
    std::array<bool, 3> active = {true, true, true};
    // A segment moves while any joint at or before it does; only moving segments can be stopped.
    auto moving = [&](int s) { return active[0] || (s >= 1 && active[1]) || (s >= 2 && active[2]); };
    auto stop_touching = [&](const std::array<double, 3>& c) {
      for (int s = 0; s < 3; ++s)
        if (moving(s) && c[s] <= options.touch_distance) {
          for (int r = 0; r <= s; ++r) active[r] = false;
          result.touching[f] = true;
        }
    };
    auto blocked = [&](const std::array<double, 3>& c) {
      for (int s = 0; s < 3; ++s)
        if (moving(s) && c[s] <= options.touch_distance) return true;
      return false;
    };
    std::array<double, 3> flex = {0, 0, 0};
    stop_touching(clearance(flex));
    while (active[0] || active[1] || active[2]) {
      std::array<double, 3> next = flex;
      for (int s = 0; s < 3; ++s)
        if (active[s]) next[s] = std::min(flex[s] + options.step * options.rates[s], limit[s]);
      const std::array<double, 3> c = clearance(next);
      if (!blocked(c)) {
        flex = next;
        for (int s = 0; s < 3; ++s) active[s] = active[s] && next[s] < limit[s];
        continue;
      }
      // The touch lies within this step: bisect the step's fraction, keeping the free side.
      auto along = [&](double t) {
        std::array<double, 3> x;
        for (int s = 0; s < 3; ++s) x[s] = flex[s] + t * (next[s] - flex[s]);
        return x;
      };
      double lo = 0, hi = 1;
      std::array<double, 3> c_hi = c;
      for (int it = 0; it < 12; ++it) {
        const double mid = 0.5 * (lo + hi);
        const std::array<double, 3> cm = clearance(along(mid));
        if (blocked(cm))
          hi = mid, c_hi = cm;
        else
          lo = mid;
      }
      flex = along(lo);
      stop_touching(c_hi);
    }
    pose = posed(flex);
    result.flexion[f] = flex;
  }
  const WorldPose world = world_pose(model, pose);
  result.contacts = anchor_contacts(model, world, side, object, object_pose, options.contact_distance);
  result.penetration = std::max(0.0, -hand_clearance(model, world, side, object, object_pose));
  return result;
}

GraspContacts anchor_contacts(const BodyModel& model, const WorldPose& world, Side side, const Scene& object,
                              const ObjectPose& object_pose, double max_distance) {
  std::vector<int32_t> ids;
  for (int k = 0; k < kAnchorsPerHand; ++k) ids.push_back(model.anchors[hand_first_anchor(side) + k]);
  const std::vector<Vec3> v = skin_vertices(SkinSet(model, ids), world);
  GraspContacts out;
  for (int k = 0; k < kAnchorsPerHand; ++k) {
    const Vec3 local = object_pose.to_object(v[k]);
    const double d = object.signed_distance(to_f(local));
    if (d > max_distance) continue;
    const ClosestPoint cp = object.closest_point(to_f(local));
    out.anchors.push_back(hand_first_anchor(side) + k);
    out.object_points.push_back({cp.point[0], cp.point[1], cp.point[2]});
    out.distances.push_back(d);
  }
  return out;
}

double hand_clearance(const BodyModel& model, const WorldPose& world, Side side, const Scene& object,
                      const ObjectPose& object_pose) {
  const std::vector<Vec3> v = skin_vertices(SkinSet(model, model.parts.at(hand_part(side))), world);
  double best = kInf;
  for (const Vec3& p : v) best = std::min(best, signed_distance(object, object_pose, p));
  return best;
}

Approach approach_object(const BodyModel& model, Pose& pose, Side side, ArmTarget& target,
                         const Vec3& direction, const Scene& object, const ObjectPose& object_pose,
                         double gap, double max_travel) {
  const Vec3 dir = normalized(direction);
  Approach out;
  for (int it = 0; it < 60; ++it) {
    out.arm = solve_arm(model, pose, side, target);
    out.clearance = hand_clearance(model, world_pose(model, pose), side, object, object_pose);
    double move = out.clearance - gap;
    // A hand that starts too close backs out, with a margin, and comes in again.
    if (move < 0) move -= 0.005;
    move = std::min(move, max_travel - out.travel);
    if (std::abs(move) < 2e-4) break;
    target.wrist = target.wrist + move * dir;
    out.travel += move;
  }
  return out;
}

}  // namespace hoidini::body
