// Grasp closing on the built-in body (body/grasp.h): the open right hand is brought against a
// cylinder and a box by approach_object, then closed; checked on the skinned mesh with the object's
// own Embree queries: every finger ends touching, no hand vertex is inside, the reported contacts
// are anchors on the surface. Without an object in reach every finger closes to its limit.
#include <gtest/gtest.h>

#include <cmath>

#include "body/builtin_body.h"
#include "body/grasp.h"
#include "geometry/mesh.h"
#include "support/meshes.h"
#include "support/assets.h"

namespace hoidini::test {
namespace {

using namespace body;

const BodyModel& builtin() {
  static const BodyModel& m = test::builtin_body();
  return m;
}

// A closed, outward cylinder about z, base at z = 0.
geometry::Mesh cylinder(float r, float h, int n) {
  geometry::Mesh m;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    const float x = r * float(std::cos(a)), y = r * float(std::sin(a));
    m.vertices.insert(m.vertices.end(), {x, y, 0.f, x, y, h});
  }
  m.vertices.insert(m.vertices.end(), {0, 0, 0, 0, 0, h});
  const int32_t bottom = 2 * n, top = 2 * n + 1;
  for (int32_t i = 0; i < n; ++i) {
    const int32_t j = (i + 1) % n;
    m.faces.insert(m.faces.end(), {2 * i, 2 * j, 2 * j + 1, 2 * i, 2 * j + 1, 2 * i + 1, bottom, 2 * j, 2 * i,
                                   top, 2 * i + 1, 2 * j + 1});
  }
  return m;
}

struct Grasped {
  Pose pose;
  GraspResult result;
};

// The right hand, open with the thumb spread, palm toward -x, fingers along +y, brought in along -x
// from palm_start until it touches, then closed.
Grasped grasp(const geometry::Scene& object, const ObjectPose& where, const Vec3& palm_start) {
  const BodyModel& m = builtin();
  const Side s = Side::Right;
  Grasped g{rest_pose(m), {}};
  set_hand_shape(m, g.pose, s, HandShape{{0.1, 0.1, 0.05}, {-0.4, 0.05, 0.05}, 0.5});
  ArmTarget t;
  t.hand = hand_orientation(s, {-1, 0, 0}, {0, 1, 0});
  t.swivel = 0.4;
  const int palm = m.anchors[palm_anchors(s)[4]];
  const Vec3 offset = mat_vec(t.hand, {m.rest_vertices[3 * palm] - m.rest_joints[3 * kRightWrist],
                                       m.rest_vertices[3 * palm + 1] - m.rest_joints[3 * kRightWrist + 1],
                                       m.rest_vertices[3 * palm + 2] - m.rest_joints[3 * kRightWrist + 2]});
  t.wrist = {palm_start[0] - offset[0], palm_start[1] - offset[1], palm_start[2] - offset[2]};
  const Approach a = approach_object(m, g.pose, s, t, {-1, 0, 0}, object, where, 0.002, 0.2);
  EXPECT_TRUE(a.arm.reachable);
  EXPECT_NEAR(a.clearance, 0.002, 5e-4) << "the open hand stops just short of the object";
  g.result = close_grasp(m, g.pose, s, object, where);
  return g;
}

// The checks of a closed grasp, on the skinned hand against the object's queries.
void expect_closed_on(const geometry::Scene& object, const ObjectPose& where, const Grasped& g) {
  const BodyModel& m = builtin();
  const WorldPose w = world_pose(m, g.pose);
  const std::vector<int32_t>& hand = m.parts.at(Part::RightHand);
  const std::vector<Vec3> v = skin_vertices(SkinSet(m, hand), w);
  auto sd = [&](const Vec3& p) {
    const Vec3 q = where.to_object(p);
    return double(object.signed_distance({float(q[0]), float(q[1]), float(q[2])}));
  };
  double deepest = 0;
  std::array<double, kFingers> nearest;
  nearest.fill(1e9);
  for (size_t k = 0; k < v.size(); ++k) {
    const double d = sd(v[k]);
    deepest = std::min(deepest, d);
    // The vertex's finger: the one whose joints carry most of its weight.
    const int32_t id = hand[k];
    int best = -1;
    float weight = 0.5f;
    for (int f = 0; f < kFingers; ++f) {
      float sum = 0;
      for (int j : finger_joints(Side::Right, f))
        for (int32_t i = m.skin_offsets[id]; i < m.skin_offsets[id + 1]; ++i)
          if (m.skin_joints[i] == j) sum += m.skin_weights[i];
      if (sum > weight) weight = sum, best = f;
    }
    if (best >= 0) nearest[best] = std::min(nearest[best], d);
  }
  EXPECT_GT(deepest, -0.001) << "a hand vertex is " << -deepest * 1e3 << " mm inside";
  EXPECT_NEAR(-g.result.penetration, std::min(deepest, 0.0), 1e-6);
  for (int f = 0; f < kFingers; ++f) {
    EXPECT_TRUE(g.result.touching[f]) << finger_name(f);
    EXPECT_LT(nearest[f], 0.002) << finger_name(f) << " is " << nearest[f] * 1e3 << " mm away";
    if (f != kThumb) {
      EXPECT_GT(g.result.flexion[f][0], 0.2) << finger_name(f) << " curls around the object";
    }
  }
  // Contacts: anchors of the right hand near the surface, with their nearest surface points.
  const GraspContacts& c = g.result.contacts;
  ASSERT_GE(c.anchors.size(), 4u);
  std::vector<int32_t> ids(c.anchors.size());
  for (size_t i = 0; i < ids.size(); ++i) ids[i] = m.anchors[c.anchors[i]];
  const std::vector<Vec3> a = skin_vertices(SkinSet(m, ids), w);
  for (size_t i = 0; i < c.anchors.size(); ++i) {
    EXPECT_GE(c.anchors[i], kAnchorsPerHand);
    EXPECT_LE(std::abs(sd(a[i])), 0.005) << "anchor " << c.anchors[i];
    EXPECT_NEAR(c.distances[i], sd(a[i]), 1e-6);
    const Vec3 p = where.to_world(c.object_points[i]);
    EXPECT_LT(std::abs(sd(p)), 1e-4) << "the contact point is on the surface";
    EXPECT_NEAR(std::hypot(p[0] - a[i][0], p[1] - a[i][1], p[2] - a[i][2]), std::abs(c.distances[i]), 1e-4);
  }
}

TEST(Grasp, ClosesOnACylinder) {
  const geometry::Scene object{cylinder(0.035f, 0.2f, 48)};
  EXPECT_GT(geometry::signed_volume(object.mesh()), 0);
  ObjectPose where;
  where.translation = {0.26, 0.30, 0.95};
  const Grasped g = grasp(object, where, {0.26 + 0.035 + 0.03, 0.30, 1.05});
  expect_closed_on(object, where, g);
}

TEST(Grasp, ClosesOnABox) {
  const geometry::Scene object{box_mesh({0.03f, 0.03f, 0.1f})};
  ObjectPose where;
  where.rotation = axis_angle_matrix({0, 0, 1}, 0.1);
  where.translation = {0.26, 0.30, 1.05};
  const Grasped g = grasp(object, where, {0.26 + 0.03 + 0.03, 0.30, 1.05});
  expect_closed_on(object, where, g);
}

TEST(Grasp, FingersWithNothingToHoldCloseToTheirLimits) {
  const BodyModel& m = builtin();
  const geometry::Scene object{cylinder(0.03f, 0.1f, 16)};
  ObjectPose far;
  far.translation = {3, 3, 0};
  Pose p = rest_pose(m);
  GraspOptions options;
  const GraspResult r = close_grasp(m, p, Side::Left, object, far, options);
  for (int f = 0; f < kFingers; ++f) {
    EXPECT_FALSE(r.touching[f]) << finger_name(f);
    const auto& limit = f == kThumb ? options.max_thumb_flexion : options.max_flexion;
    for (int s = 0; s < 3; ++s) EXPECT_NEAR(r.flexion[f][s], limit[s], 1e-12);
  }
  EXPECT_TRUE(r.contacts.anchors.empty());
  EXPECT_EQ(r.penetration, 0);
  // The pose holds the closed fingers: each joint turned by its flexion about its own axis.
  const HandAxes axes = hand_axes(m, Side::Left);
  for (int f = 0; f < kFingers; ++f)
    for (int s = 0; s < 3; ++s)
      EXPECT_LT(rotation_distance(p.rotation(finger_joints(Side::Left, f)[s]),
                                  axis_angle_matrix(axes.flexion[f][s], r.flexion[f][s])),
                1e-6);
}

TEST(Grasp, AnObstacleStopsTheFingers) {
  // A slab 1 cm below the pads of the flat rest hand's fingers: they curl onto it and stop there.
  const BodyModel& m = builtin();
  const geometry::Scene nothing{cylinder(0.03f, 0.1f, 16)};
  ObjectPose far;
  far.translation = {3, 3, 0};
  Pose p = rest_pose(m);
  double lowest = 1e9;
  for (int f = kIndex; f <= kPinky; ++f)
    for (int a : finger_anchors(Side::Right, f))
      lowest = std::min(lowest, double(m.rest_vertices[3 * m.anchors[a] + 2]));
  geometry::Mesh slab = box_mesh({0.15f, 0.15f, 0.01f});
  geometry::translate(slab, {0.95, 0, lowest - 0.02});
  const geometry::Scene table{slab};
  GraspOptions options;
  options.obstacle = &table;
  const GraspResult r = close_grasp(m, p, Side::Right, nothing, far, options);
  const std::vector<Vec3> v = skin_vertices(SkinSet(m, m.parts.at(Part::RightHand)), world_pose(m, p));
  for (int f = kIndex; f <= kPinky; ++f) {
    EXPECT_TRUE(r.touching[f]) << finger_name(f);
    EXPECT_GT(r.flexion[f][2], 0.05) << finger_name(f) << " curled";
    EXPECT_LT(r.flexion[f][0], options.max_flexion[0] - 0.5) << finger_name(f) << " stopped early";
  }
  for (const Vec3& x : v) EXPECT_GT(table.signed_distance({float(x[0]), float(x[1]), float(x[2])}), -1e-3);
}

}  // namespace
}  // namespace hoidini::test
