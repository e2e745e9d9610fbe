// The built-in body (assets/body/builtin_body.safetensors, made by tools/make_body): regeneration is
// byte-identical, and the body is a plausible, closed, well-rigged person that does not intersect
// itself in eleven test poses posed with the library's forward kinematics and skinning.
//
// HOIDINI_POSE_DUMP=DIR writes the posed meshes as OBJ files (for scripts/render_body.py) and, per
// pose, the intersecting face pairs found (NAME.hits, one pair a line).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "body/body_io.h"
#include "body/builtin_body.h"
#include "body/kinematics.h"
#include "body/rotations.h"
#include "body/skinning.h"
#include "nn/arena.h"
#include "support/errors.h"
#include "support/assets.h"

namespace hoidini::test {
namespace {

using body::BodyModel;
using body::kJoints;
using body::Part;

using P3 = std::array<double, 3>;
P3 sub(P3 a, P3 b) {
  return {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
}
double dot(P3 a, P3 b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
P3 cross(P3 a, P3 b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dist(P3 a, P3 b) {
  return std::sqrt(dot(sub(a, b), sub(a, b)));
}

const BodyModel& builtin() {
  static const BodyModel& m = test::builtin_body();
  return m;
}

P3 vertex(const std::vector<double>& v, int i) {
  return {v[3 * i], v[3 * i + 1], v[3 * i + 2]};
}
P3 rest_vertex(const BodyModel& m, int i) {
  return {m.rest_vertices[3 * i], m.rest_vertices[3 * i + 1], m.rest_vertices[3 * i + 2]};
}
P3 rest_joint(const BodyModel& m, int j) {
  return {m.rest_joints[3 * j], m.rest_joints[3 * j + 1], m.rest_joints[3 * j + 2]};
}

// ---- mesh checks (the test's own, independent of the generator's) ----

// Empty when every edge is traversed exactly once each way and V - E + F = 2.
std::string closed_sphere_problem(int64_t nv, const std::vector<int32_t>& faces) {
  std::set<std::pair<int, int>> directed;
  for (size_t f = 0; f < faces.size(); f += 3)
    for (int k = 0; k < 3; ++k) {
      const int a = faces[f + k], b = faces[f + (k + 1) % 3];
      if (a == b) return "degenerate face " + std::to_string(f / 3);
      if (!directed.insert({a, b}).second) return "edge traversed twice the same way";
    }
  for (const auto& [a, b] : directed)
    if (!directed.count({b, a})) return "open edge " + std::to_string(a) + "-" + std::to_string(b);
  std::vector<char> used(nv, 0);
  for (int32_t i : faces) used[i] = 1;
  const int64_t v = std::count(used.begin(), used.end(), 1);
  const int64_t euler =
      v - static_cast<int64_t>(directed.size() / 2) + static_cast<int64_t>(faces.size() / 3);
  if (euler != 2) return "Euler characteristic " + std::to_string(euler);
  return "";
}

double signed_volume(const std::vector<double>& v, const std::vector<int32_t>& faces) {
  double vol = 0;
  for (size_t f = 0; f < faces.size(); f += 3)
    vol += dot(vertex(v, faces[f]), cross(vertex(v, faces[f + 1]), vertex(v, faces[f + 2])));
  return vol / 6;
}

std::vector<P3> vertex_normals(const std::vector<double>& v, const std::vector<int32_t>& faces) {
  std::vector<P3> n(v.size() / 3, P3{0, 0, 0});
  for (size_t f = 0; f < faces.size(); f += 3) {
    const P3 a = vertex(v, faces[f]);
    const P3 c = cross(sub(vertex(v, faces[f + 1]), a), sub(vertex(v, faces[f + 2]), a));
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) n[faces[f + k]][d] += c[d];
  }
  for (P3& x : n) {
    const double l = std::sqrt(dot(x, x));
    for (double& c : x) c /= l;
  }
  return n;
}

// Segment pq against triangle abc (Moller-Trumbore, parameters inside the closed ranges).
bool segment_hits_triangle(P3 p, P3 q, P3 a, P3 b, P3 c) {
  const P3 d = sub(q, p), e1 = sub(b, a), e2 = sub(c, a);
  const P3 h = cross(d, e2);
  const double det = dot(e1, h);
  if (std::abs(det) < 1e-18) return false;  // parallel (coplanar contact is not a crossing)
  const double inv = 1.0 / det;
  const P3 s = sub(p, a);
  const double u = dot(s, h) * inv;
  if (u < 0 || u > 1) return false;
  const P3 qv = cross(s, e1);
  const double w = dot(d, qv) * inv;
  if (w < 0 || u + w > 1) return false;
  const double t = dot(e2, qv) * inv;
  return t >= 0 && t <= 1;
}

bool triangles_intersect(const std::array<P3, 3>& s, const std::array<P3, 3>& t) {
  for (int k = 0; k < 3; ++k)
    if (segment_hits_triangle(s[k], s[(k + 1) % 3], t[0], t[1], t[2]) ||
        segment_hits_triangle(t[k], t[(k + 1) % 3], s[0], s[1], s[2]))
      return true;
  return false;
}

// Pairs of faces sharing no vertex that intersect, found through a uniform grid of face bounds.
std::vector<std::pair<int, int>> self_intersections(const std::vector<double>& v,
                                                    const std::vector<int32_t>& faces) {
  const int nf = static_cast<int>(faces.size() / 3);
  constexpr double cell = 0.03;
  std::vector<std::array<P3, 3>> tri(nf);
  std::vector<std::array<int64_t, 6>> box(nf);
  std::unordered_map<int64_t, std::vector<int>> grid;
  auto key = [](int64_t x, int64_t y, int64_t z) {
    return (x + 1000) + 2048 * ((y + 1000) + 2048 * (z + 1000));
  };
  for (int f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) tri[f][k] = vertex(v, faces[3 * f + k]);
    for (int d = 0; d < 3; ++d) {
      const double lo = std::min({tri[f][0][d], tri[f][1][d], tri[f][2][d]});
      const double hi = std::max({tri[f][0][d], tri[f][1][d], tri[f][2][d]});
      box[f][d] = static_cast<int64_t>(std::floor(lo / cell));
      box[f][d + 3] = static_cast<int64_t>(std::floor(hi / cell));
    }
    for (int64_t x = box[f][0]; x <= box[f][3]; ++x)
      for (int64_t y = box[f][1]; y <= box[f][4]; ++y)
        for (int64_t z = box[f][2]; z <= box[f][5]; ++z) grid[key(x, y, z)].push_back(f);
  }
  std::vector<std::pair<int, int>> hits;
  for (int f = 0; f < nf; ++f)
    for (int64_t x = box[f][0]; x <= box[f][3]; ++x)
      for (int64_t y = box[f][1]; y <= box[f][4]; ++y)
        for (int64_t z = box[f][2]; z <= box[f][5]; ++z)
          for (int g : grid[key(x, y, z)]) {
            if (g <= f) continue;
            // Each pair once: in the first cell both boxes share.
            if (x != std::max(box[f][0], box[g][0]) || y != std::max(box[f][1], box[g][1]) ||
                z != std::max(box[f][2], box[g][2]))
              continue;
            bool shared = false;
            for (int a = 0; a < 3; ++a)
              for (int b = 0; b < 3; ++b) shared |= faces[3 * f + a] == faces[3 * g + b];
            if (!shared && triangles_intersect(tri[f], tri[g])) hits.push_back({f, g});
          }
  return hits;
}

// ---- test poses ----

struct Rot {
  std::array<double, 9> m{1, 0, 0, 0, 1, 0, 0, 0, 1};
};
Rot operator*(const Rot& a, const Rot& b) {
  Rot r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      r.m[3 * i + j] = 0;
      for (int k = 0; k < 3; ++k) r.m[3 * i + j] += a.m[3 * i + k] * b.m[3 * k + j];
    }
  return r;
}
// A rotation by `deg` degrees about axis x, y or z (0, 1, 2) of the parent's frame.
Rot axis_rot(int axis, double deg) {
  double aa[3] = {0, 0, 0};
  aa[axis] = deg * M_PI / 180;
  Rot r;
  body::axis_angle_to_matrix<double>(r.m.data(), aa);
  return r;
}
Rot rx(double d) {
  return axis_rot(0, d);
}
Rot ry(double d) {
  return axis_rot(1, d);
}
Rot rz(double d) {
  return axis_rot(2, d);
}
// The same motion on the other side of the body: mirrored through the x = 0 plane.
Rot mirrored(const Rot& r) {
  Rot m = r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if ((i == 0) != (j == 0)) m.m[3 * i + j] = -m.m[3 * i + j];
  return m;
}

// Right-side joints; the left twin is the joint before (body) or 15 before (fingers).
constexpr int kRHip = 2, kRKnee = 5, kRAnkle = 8, kRCollar = 14, kRShoulder = 17, kRElbow = 19, kRWrist = 21,
              kRIndex = 37, kRMiddle = 40, kRPinky = 43, kRRing = 46, kRThumb = 49;
int left_of(int right) {
  return right >= body::kRightHandFirstJoint ? right - body::kHandJoints : right - 1;
}

struct PoseSpec {
  std::string name;
  std::array<Rot, kJoints> local;
  void set(int joint, const Rot& r) { local[joint] = r; }
  void right(int joint, const Rot& r) { local[joint] = r; }
  void left(int right_joint, const Rot& r_as_right) { local[left_of(right_joint)] = mirrored(r_as_right); }
  void both(int right_joint, const Rot& r) { right(right_joint, r), left(right_joint, r); }
};

// Finger flexion toward the palm (palm down, fingers along +x on the right): about +y.
void curl(PoseSpec& p, bool right_hand, bool left_hand, std::array<double, 3> deg,
          std::array<double, 3> thumb_rx, std::array<double, 3> thumb_flex) {
  for (int f : {kRIndex, kRMiddle, kRRing, kRPinky})
    for (int s = 0; s < 3; ++s) {
      if (right_hand) p.right(f + s, ry(deg[s]));
      if (left_hand) p.left(f + s, ry(deg[s]));
    }
  for (int s = 0; s < 3; ++s) {
    const Rot t = rx(thumb_rx[s]) * rz(-thumb_flex[s]);
    if (right_hand) p.right(kRThumb + s, t);
    if (left_hand) p.left(kRThumb + s, t);
  }
}

std::vector<PoseSpec> test_poses() {
  std::vector<PoseSpec> poses;
  auto add = [&](const std::string& name) -> PoseSpec& {
    poses.push_back(PoseSpec{name, {}});
    return poses.back();
  };
  add("rest");
  {
    PoseSpec& p = add("reach_forward");
    p.both(kRShoulder, rz(75) * ry(15));
    p.set(3, rx(-8));
    curl(p, true, true, {15, 15, 10}, {0, 0, 0}, {10, 10, 10});
  }
  {
    PoseSpec& p = add("grasp");
    p.both(kRShoulder, ry(20));
    curl(p, true, true, {48, 55, 38}, {-60, 0, 0}, {-30, 0, 45});
  }
  {
    PoseSpec& p = add("lift");
    p.both(kRShoulder, rz(20) * ry(65));
    p.both(kRElbow, rz(90));
    curl(p, true, true, {40, 50, 30}, {-20, 0, 0}, {0, 10, 10});
  }
  {
    PoseSpec& p = add("drink");
    p.right(kRCollar, rz(15));
    p.right(kRShoulder, rz(70) * ry(-10) * rx(30));
    p.right(kRElbow, rz(105));
    p.right(kRWrist, ry(30));
    p.set(9, rx(-8));
    p.set(12, rx(-15));
    p.set(15, rx(-10));
    curl(p, true, false, {40, 50, 30}, {-20, 0, 0}, {0, 10, 10});
  }
  {
    PoseSpec& p = add("wave");
    p.right(kRShoulder, ry(-15) * rx(90));
    p.right(kRElbow, rz(90));
    p.right(kRWrist, rz(-20));
  }
  {
    PoseSpec& p = add("knee_bend");
    p.both(kRHip, rx(50));
    p.both(kRKnee, rx(-70));
    p.both(kRAnkle, rx(20));
    p.set(3, rx(-15));
    p.both(kRShoulder, rz(60) * ry(20));
  }
  {
    PoseSpec& p = add("look_left");
    p.set(12, rz(25));
    p.set(15, rz(25) * rx(-10));
  }
  {
    PoseSpec& p = add("look_right");
    p.set(12, rz(-25));
    p.set(15, rz(-25) * rx(10));
  }
  {
    PoseSpec& p = add("pinch");
    p.right(kRShoulder, ry(20));
    p.right(kRIndex, ry(35));
    p.right(kRIndex + 1, ry(45));
    p.right(kRIndex + 2, ry(25));
    for (int f : {kRMiddle, kRRing, kRPinky})
      for (int s = 0; s < 3; ++s) p.right(f + s, ry(std::array<double, 3>{30, 40, 25}[s]));
    p.right(kRThumb, rx(-45));
    p.right(kRThumb + 2, rz(-30));
  }
  {
    PoseSpec& p = add("two_hand_hold");
    p.both(kRShoulder, rz(55) * ry(35));
    p.both(kRElbow, rz(45));
    curl(p, true, true, {25, 30, 20}, {-20, 0, 0}, {10, 10, 10});
  }
  return poses;
}

struct Posed {
  std::vector<double> vertices;  // [V, 3]
  std::vector<double> joints;    // [52, 3]
  std::vector<double> global;    // [52, 3, 3]
  // Where a point of the rest body that moves rigidly with joint j is in this pose.
  P3 carried(int j, P3 rest, const BodyModel& m) const {
    const P3 d = sub(rest, rest_joint(m, j));
    P3 out;
    for (int r = 0; r < 3; ++r)
      out[r] = joints[3 * j + r] + global[9 * j + 3 * r] * d[0] + global[9 * j + 3 * r + 1] * d[1] +
               global[9 * j + 3 * r + 2] * d[2];
    return out;
  }
};

Posed pose_body(const BodyModel& m, const PoseSpec& p) {
  std::vector<double> local(kJoints * 9), trans(3);
  Posed out;
  std::vector<double>& global = out.global;
  global.resize(kJoints * 9);
  out.joints.resize(kJoints * 3);
  for (int j = 0; j < kJoints; ++j)
    std::copy(p.local[j].m.begin(), p.local[j].m.end(), local.begin() + 9 * j);
  for (int c = 0; c < 3; ++c) trans[c] = m.rest_joints[c];
  body::forward_kinematics<double>(nn::View<double>(global.data(), {1, kJoints, 3, 3}),
                                   nn::View<double>(out.joints.data(), {1, kJoints, 3}),
                                   nn::CView<double>(local.data(), {1, kJoints, 3, 3}),
                                   nn::CView<double>(trans.data(), {1, 3}),
                                   nn::CView<float>(m.rest_joints.data(), {kJoints, 3}));
  const body::SkinSet set(m);
  out.vertices.resize(3 * m.num_vertices());
  nn::Arena arena(1 << 20);
  body::skin_forward<double>(nn::View<double>(out.vertices.data(), {1, set.size(), 3}), {}, set,
                             nn::CView<double>(global.data(), {1, kJoints, 3, 3}),
                             nn::CView<double>(out.joints.data(), {1, kJoints, 3}), {}, arena);
  return out;
}

void dump_obj(const std::string& path, const std::vector<double>& v, const std::vector<int32_t>& faces) {
  std::ofstream o(path);
  for (size_t i = 0; i < v.size(); i += 3) o << "v " << v[i] << ' ' << v[i + 1] << ' ' << v[i + 2] << '\n';
  for (size_t f = 0; f < faces.size(); f += 3)
    o << "f " << faces[f] + 1 << ' ' << faces[f + 1] + 1 << ' ' << faces[f + 2] + 1 << '\n';
}

std::vector<double> rest_positions(const BodyModel& m) {
  return std::vector<double>(m.rest_vertices.begin(), m.rest_vertices.end());
}

// Anchor ids within a hand (tools/body_gen/rig.h kAnchorNames).
constexpr int kThumbTip = 3, kIndexTip = 7, kMiddleTip = 11, kPalmMid = 24;

// ---- tests ----

TEST(BuiltinBody, RegenerationIsByteIdentical) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "hoidini_test_builtin_body";
  std::filesystem::create_directories(dir);
  const std::string out = (dir / "regenerated.safetensors").string();
  const std::string cmd = std::string(HOIDINI_MAKE_BODY) + " " + out + " 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  auto bytes = [](const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    return std::vector<char>(std::istreambuf_iterator<char>(f), {});
  };
  const std::vector<char> a = bytes(out), b = bytes(builtin_body_file());
  EXPECT_FALSE(a.empty());
  EXPECT_TRUE(a == b) << "tools/make_body no longer reproduces " << builtin_body_file()
                      << ": regenerate it (make_body " << builtin_body_file() << ") and commit";
  std::filesystem::remove_all(dir);
}

TEST(BuiltinBody, LoadsValidatesAndRoundTrips) {
  const BodyModel& m = builtin();
  EXPECT_EQ(m.name, "builtin");
  m.validate();
  EXPECT_EQ(body::body_model_metadata(builtin_body_file()).at("generator"), "tools/make_body");
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "hoidini_test_body_io";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "copy.safetensors").string();
  body::save_body_model(m, path);
  const BodyModel r = body::load_body_model(path);
  EXPECT_EQ(r.rest_vertices, m.rest_vertices);
  EXPECT_EQ(r.faces, m.faces);
  EXPECT_EQ(r.rest_joints, m.rest_joints);
  EXPECT_EQ(r.skin_offsets, m.skin_offsets);
  EXPECT_EQ(r.skin_joints, m.skin_joints);
  EXPECT_EQ(r.skin_weights, m.skin_weights);
  EXPECT_EQ(r.anchors, m.anchors);
  for (int s = 0; s < 2; ++s) {
    EXPECT_EQ(r.hands[s].vertices, m.hands[s].vertices);
    EXPECT_EQ(r.hands[s].rim, m.hands[s].rim);
    EXPECT_EQ(r.hands[s].faces, m.hands[s].faces);
  }
  EXPECT_EQ(r.parts, m.parts);
  // A broken model is refused on load, naming what is wrong.
  BodyModel bad = m;
  bad.skin_weights[0] += 0.5f;
  EXPECT_TRUE(contains(error_of([&] { body::save_body_model(bad, path); }), "sum to")) << "save validates";
  std::filesystem::remove_all(dir);
}

TEST(BuiltinBody, MissingAssetIsAClearError) {
  const std::string missing = "/nonexistent/builtin_body.safetensors";
  const std::string msg = error_of([&] { body::load_builtin_body(missing); });
  EXPECT_TRUE(contains(msg, missing) && contains(msg, "not found")) << msg;
}

TEST(BuiltinBody, AnAdultStandingAtTheOriginFacingPlusY) {
  const BodyModel& m = builtin();
  const int64_t nv = m.num_vertices();
  EXPECT_GE(nv, 3000);
  EXPECT_LE(nv, 8000);
  P3 lo{1e9, 1e9, 1e9}, hi{-1e9, -1e9, -1e9};
  for (int i = 0; i < nv; ++i)
    for (int d = 0; d < 3; ++d)
      lo[d] = std::min(lo[d], rest_vertex(m, i)[d]), hi[d] = std::max(hi[d], rest_vertex(m, i)[d]);
  const double height = hi[2] - lo[2];
  EXPECT_GE(height, 1.65);
  EXPECT_LE(height, 1.75);
  EXPECT_NEAR(lo[2], 0.0, 1e-6) << "feet on the floor";
  EXPECT_GT(hi[0] - lo[0], 0.95 * height) << "arms horizontal: the span is about the height";
  EXPECT_NEAR(0.5 * (lo[0] + hi[0]), 0.0, 0.01);
  EXPECT_NEAR(m.rest_joints[0], 0.0, 1e-6);
  EXPECT_NEAR(m.rest_joints[1], 0.0, 0.02);
  // The nose: the front-most point of the head, on the midline, ahead of the face.
  int nose = -1;
  for (int i = 0; i < nv; ++i)
    if (rest_vertex(m, i)[2] > 1.5 && (nose < 0 || rest_vertex(m, i)[1] > rest_vertex(m, nose)[1])) nose = i;
  EXPECT_LT(std::abs(rest_vertex(m, nose)[0]), 0.01);
  EXPECT_GT(rest_vertex(m, nose)[1], rest_joint(m, body::kHead)[1] + 0.09);
  // Human proportions: joints where an adult's are, left = -x (facing +y with z up).
  EXPECT_GT(rest_joint(m, 15)[2], 0.85 * height);
  EXPECT_NEAR(rest_joint(m, 0)[2], 0.55 * height, 0.05);
  EXPECT_NEAR(rest_joint(m, 18)[2], rest_joint(m, 16)[2], 0.01) << "arms horizontal";
  for (int right : {kRHip, kRKnee, kRAnkle, kRCollar, kRShoulder, kRElbow, kRWrist}) {
    EXPECT_GT(rest_joint(m, right)[0], 0.05);
    EXPECT_LT(rest_joint(m, left_of(right))[0], -0.05);
  }
  const double arm = dist(rest_joint(m, 16), rest_joint(m, 18)) + dist(rest_joint(m, 18), rest_joint(m, 20));
  const double leg = dist(rest_joint(m, 1), rest_joint(m, 4)) + dist(rest_joint(m, 4), rest_joint(m, 7));
  EXPECT_NEAR(arm / height, 0.30, 0.03);
  EXPECT_NEAR(leg / height, 0.45, 0.04);
  // Foot joints (the toe bases, spec 11.2's foot-skate joints) near the floor, ahead of the ankles.
  for (int j : {body::kLeftFoot, body::kRightFoot}) {
    EXPECT_LT(rest_joint(m, j)[2], 0.05);
    EXPECT_GT(rest_joint(m, j)[1], rest_joint(m, j - 3)[1] + 0.08);
  }
}

TEST(BuiltinBody, LeftRightSymmetric) {
  const BodyModel& m = builtin();
  const int64_t nv = m.num_vertices();
  for (int j = 0; j < kJoints; ++j) {
    const int t = j >= body::kRightHandFirstJoint                             ? j - body::kHandJoints
                  : j >= body::kLeftHandFirstJoint                            ? j + body::kHandJoints
                  : std::string(body::kJointNames[j]).rfind("left_", 0) == 0  ? j + 1
                  : std::string(body::kJointNames[j]).rfind("right_", 0) == 0 ? j - 1
                                                                              : j;
    const P3 a = rest_joint(m, j), b = rest_joint(m, t);
    EXPECT_NEAR(a[0], -b[0], 1e-6) << body::kJointNames[j];
    EXPECT_NEAR(a[1], b[1], 1e-6) << body::kJointNames[j];
    EXPECT_NEAR(a[2], b[2], 1e-6) << body::kJointNames[j];
  }
  // Every vertex's mirror image lies on the surface (within the sampling of the mesh).
  double worst = 0, mean = 0;
  for (int i = 0; i < nv; ++i) {
    P3 p = rest_vertex(m, i);
    p[0] = -p[0];
    double best = 1e9;
    for (int k = 0; k < nv; ++k) best = std::min(best, dist(p, rest_vertex(m, k)));
    worst = std::max(worst, best);
    mean += best / nv;
  }
  EXPECT_LT(mean, 0.006);
  EXPECT_LT(worst, 0.03);
}

TEST(BuiltinBody, ClosedManifoldOutward) {
  const BodyModel& m = builtin();
  EXPECT_EQ(closed_sphere_problem(m.num_vertices(), m.faces), "");
  const double vol = signed_volume(rest_positions(m), m.faces);
  EXPECT_GT(vol, 0.050) << "outward faces, an adult's volume (m^3)";
  EXPECT_LT(vol, 0.090);
  std::vector<char> used(m.num_vertices(), 0);
  for (int32_t i : m.faces) used[i] = 1;
  EXPECT_EQ(std::count(used.begin(), used.end(), 0), 0) << "every vertex is on the surface";
}

TEST(BuiltinBody, SkinningIsLocalAndSparse) {
  const BodyModel& m = builtin();
  for (int64_t v = 0; v < m.num_vertices(); ++v) {
    EXPECT_LE(m.skin_offsets[v + 1] - m.skin_offsets[v], 4);
    // A vertex follows bones near it: within 25 cm of each influencing joint's bone (the segments to
    // its children).
    const P3 p = rest_vertex(m, static_cast<int>(v));
    for (int32_t k = m.skin_offsets[v]; k < m.skin_offsets[v + 1]; ++k) {
      const int j = m.skin_joints[k];
      double d = dist(p, rest_joint(m, j));
      for (int c = j + 1; c < kJoints; ++c) {
        if (body::kParents[c] != j) continue;
        const P3 a = rest_joint(m, j), ab = sub(rest_joint(m, c), a);
        const double t = std::clamp(dot(sub(p, a), ab) / dot(ab, ab), 0.0, 1.0);
        d = std::min(d, dist(p, {a[0] + t * ab[0], a[1] + t * ab[1], a[2] + t * ab[2]}));
      }
      EXPECT_LT(d, 0.25) << "vertex " << v << " skinned to " << body::kJointNames[j];
    }
  }
  // Every joint moves something, and the finger tips follow the distal finger bones.
  std::vector<double> total(kJoints, 0);
  for (size_t k = 0; k < m.skin_joints.size(); ++k) total[m.skin_joints[k]] += m.skin_weights[k];
  for (int j = 0; j < kJoints; ++j) EXPECT_GT(total[j], 0.5) << body::kJointNames[j];
  for (int side = 0; side < 2; ++side) {
    const int a = m.anchors[side * 30 + kIndexTip];
    const int distal = (side == 0 ? body::kLeftHandFirstJoint : body::kRightHandFirstJoint) + 2;
    double w = 0;
    for (int32_t k = m.skin_offsets[a]; k < m.skin_offsets[a + 1]; ++k)
      if (m.skin_joints[k] == distal) w = m.skin_weights[k];
    EXPECT_GT(w, 0.9);
  }
}

TEST(BuiltinBody, AnchorsOnThePalmarSide) {
  const BodyModel& m = builtin();
  const std::vector<P3> n = vertex_normals(rest_positions(m), m.faces);
  std::set<int> distinct(m.anchors.begin(), m.anchors.end());
  EXPECT_EQ(distinct.size(), size_t{60});
  for (int side = 0; side < 2; ++side) {
    const auto& hand = m.parts.at(side == 0 ? Part::LeftHand : Part::RightHand);
    const std::set<int> in_hand(hand.begin(), hand.end());
    for (int k = 0; k < 30; ++k) {
      const int a = m.anchors[side * 30 + k];
      EXPECT_TRUE(in_hand.count(a)) << "anchor " << side * 30 + k;
      EXPECT_LT(n[a][2], -0.3) << "anchor " << side * 30 + k << " faces away from the palm (palm normal -z)";
      // Mirror images of each other.
      P3 p = rest_vertex(m, a);
      p[0] = -p[0];
      if (side == 0) {
        EXPECT_LT(dist(p, rest_vertex(m, m.anchors[30 + k])), 0.01) << "anchor " << k;
      }
    }
  }
}

TEST(BuiltinBody, HandMeshesClosedAndOnTheHands) {
  const BodyModel& m = builtin();
  for (int side = 0; side < 2; ++side) {
    const body::HandMesh& h = m.hands[side];
    EXPECT_EQ(h.faces.size(), size_t{3 * 1100});
    EXPECT_EQ(closed_sphere_problem(static_cast<int64_t>(h.vertices.size()) + 1, h.faces), "");
    // Outward: the volume with the cap at the rim's mean is positive and about a hand's.
    std::vector<double> v;
    for (int32_t i : h.vertices)
      for (int d = 0; d < 3; ++d) v.push_back(m.rest_vertices[3 * i + d]);
    P3 cap{0, 0, 0};
    for (int32_t i : h.rim)
      for (int d = 0; d < 3; ++d) cap[d] += m.rest_vertices[3 * i + d] / h.rim.size();
    v.insert(v.end(), cap.begin(), cap.end());
    const double vol = signed_volume(v, h.faces);
    EXPECT_GT(vol, 2e-4);
    EXPECT_LT(vol, 8e-4);
    const auto& hand = m.parts.at(side == 0 ? Part::LeftHand : Part::RightHand);
    const std::set<int> in_hand(hand.begin(), hand.end()), kept(h.vertices.begin(), h.vertices.end());
    for (int32_t i : h.vertices) EXPECT_TRUE(in_hand.count(i));
    for (int32_t i : h.rim) EXPECT_TRUE(kept.count(i)) << "the rim is kept";
    EXPECT_GE(h.rim.size(), size_t{12});
  }
}

TEST(BuiltinBody, PartsArePlausible) {
  const BodyModel& m = builtin();
  auto mean_of = [&](Part p) {
    P3 c{0, 0, 0};
    for (int32_t i : m.parts.at(p))
      for (int d = 0; d < 3; ++d) c[d] += m.rest_vertices[3 * i + d] / m.parts.at(p).size();
    return c;
  };
  for (Part p : {Part::LeftHand, Part::RightHand, Part::LeftForeArm, Part::RightForeArm, Part::LeftArm,
                 Part::RightArm, Part::Hips, Part::Spine, Part::Spine1, Part::Spine2})
    EXPECT_GE(m.parts.at(p).size(), size_t{30}) << body::part_name(p);
  // Arm parts in order along the arm, each between its joints; torso parts stacked upward.
  for (int side = 0; side < 2; ++side) {
    const double s = side == 0 ? -1 : 1;
    const Part hand = side == 0 ? Part::LeftHand : Part::RightHand;
    const Part fore = side == 0 ? Part::LeftForeArm : Part::RightForeArm;
    const Part arm = side == 0 ? Part::LeftArm : Part::RightArm;
    const double xs = s * rest_joint(m, 16 + side)[0], xe = s * rest_joint(m, 18 + side)[0],
                 xw = s * rest_joint(m, 20 + side)[0];
    EXPECT_GT(s * mean_of(hand)[0], xw);
    EXPECT_GT(s * mean_of(fore)[0], xe);
    EXPECT_LT(s * mean_of(fore)[0], xw);
    EXPECT_GT(s * mean_of(arm)[0], xs);
    EXPECT_LT(s * mean_of(arm)[0], xe);
    for (int32_t i : m.parts.at(hand)) EXPECT_GT(s * m.rest_vertices[3 * i], xw - 0.01);
  }
  EXPECT_LT(mean_of(Part::Hips)[2], mean_of(Part::Spine)[2]);
  EXPECT_LT(mean_of(Part::Spine)[2], mean_of(Part::Spine1)[2]);
  EXPECT_LT(mean_of(Part::Spine1)[2], mean_of(Part::Spine2)[2]);
  std::set<int> seen;
  for (const auto& [p, ids] : m.parts)
    for (int32_t i : ids) EXPECT_TRUE(seen.insert(i).second) << "vertex " << i << " in two parts";
}

TEST(BuiltinBody, NoSelfIntersectionInTestPoses) {
  const BodyModel& m = builtin();
  const char* dump = std::getenv("HOIDINI_POSE_DUMP");
  for (const PoseSpec& p : test_poses()) {
    const Posed posed = pose_body(m, p);
    if (dump) dump_obj(std::string(dump) + "/" + p.name + ".obj", posed.vertices, m.faces);
    const auto hits = self_intersections(posed.vertices, m.faces);
    if (dump) {
      std::ofstream o(std::string(dump) + "/" + p.name + ".hits");
      for (auto [a, b] : hits) o << a << ' ' << b << '\n';
    }
    EXPECT_TRUE(hits.empty()) << p.name << ": " << hits.size() << " intersecting face pairs, e.g. faces "
                              << hits[0].first << " and " << hits[0].second;
  }
}

TEST(BuiltinBody, TestPosesDoWhatTheyAreNamedFor) {
  const BodyModel& m = builtin();
  std::map<std::string, Posed> posed;
  for (const PoseSpec& p : test_poses()) posed[p.name] = pose_body(m, p);
  auto anchor = [&](const std::string& pose, int side, int k) {
    return vertex(posed[pose].vertices, m.anchors[side * 30 + k]);
  };
  auto joint = [&](const std::string& pose, int j) { return vertex(posed[pose].joints, j); };
  const P3 mouth{0, 0.095, 1.56};  // between the nose and the chin of the rest head
  EXPECT_GT(joint("reach_forward", kRWrist)[1], 0.45);
  // Grasp: the finger tips come round under the palm, about a 7 cm cylinder's width below it.
  for (int side = 0; side < 2; ++side) {
    const double below = joint("grasp", 20 + side)[2] - anchor("grasp", side, kMiddleTip)[2];
    EXPECT_GT(below, 0.04);
    EXPECT_LT(below, 0.10);
  }
  EXPECT_LT(std::abs(joint("lift", kRWrist)[2] - joint("lift", kRElbow)[2]), 0.08) << "forearm level";
  EXPECT_GT(joint("lift", kRWrist)[1] - joint("lift", kRElbow)[1], 0.2) << "elbow bent 90 degrees";
  EXPECT_LT(dist(anchor("drink", 1, kPalmMid), posed["drink"].carried(body::kHead, mouth, m)), 0.12);
  EXPECT_GT(anchor("wave", 1, kMiddleTip)[2], 1.70);
  EXPECT_GT(joint("knee_bend", kRKnee)[1], 0.25);
  EXPECT_LT(dist(anchor("pinch", 1, kThumbTip), anchor("pinch", 1, kIndexTip)), 0.02);
  const P3 l = joint("two_hand_hold", 20), r = joint("two_hand_hold", 21);
  EXPECT_GT(std::min(l[1], r[1]), 0.3);
  EXPECT_GT(dist(l, r), 0.15);
  EXPECT_LT(dist(l, r), 0.5);
  // Looking left turns the nose toward -x.
  int nose = 0;
  for (int i = 0; i < m.num_vertices(); ++i)
    if (rest_vertex(m, i)[1] > rest_vertex(m, nose)[1] && rest_vertex(m, i)[2] > 1.5) nose = i;
  EXPECT_LT(vertex(posed["look_left"].vertices, nose)[0], -0.03);
  EXPECT_GT(vertex(posed["look_right"].vertices, nose)[0], 0.03);
}

}  // namespace
}  // namespace hoidini::test
