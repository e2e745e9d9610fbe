#include "body_gen/rig.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "nn/check.h"

namespace hoidini::body_gen {
namespace {

using body::kJoints;
using body::kParents;

// Half-width of the skin blend across the joint between a bone and its parent (metres): about the
// limb's radius there, so that a bend spreads over the flesh around the joint.
double blend_radius(int j) {
  if (j >= body::kLeftHandFirstJoint) {
    const int k = (j - body::kLeftHandFirstJoint) % body::kHandJoints;  // finger * 3 + segment
    const bool thumb = k >= 12;
    const int seg = k % 3;
    if (thumb) return seg == 0 ? 0.016 : seg == 1 ? 0.011 : 0.008;
    return seg == 0 ? 0.016 : seg == 1 ? 0.010 : 0.008;
  }
  switch (j) {
    case 1:
    case 2:
      return 0.090;  // hips
    case 4:
    case 5:
      return 0.090;  // knees
    case 7:
    case 8:
      return 0.040;  // ankles
    case 10:
    case 11:
      return 0.025;  // toes
    case 3:
      return 0.070;
    case 6:
    case 9:
      return 0.060;
    case 12:
      return 0.040;  // neck
    case 15:
      return 0.035;  // head
    case 13:
    case 14:
      return 0.070;  // collars
    case 16:
    case 17:
      return 0.110;  // shoulders
    case 18:
    case 19:
      return 0.120;  // elbows
    case 20:
    case 21:
      return 0.025;  // wrists
    default:
      return 0.05;
  }
}

std::array<std::vector<int>, kJoints> children() {
  std::array<std::vector<int>, kJoints> c;
  for (int j = 1; j < kJoints; ++j) c[kParents[j]].push_back(j);
  return c;
}

// Skin weights: each vertex starts bound to the joint owning its surface, then takes the
// area-weighted average of those bindings over a geodesic ball whose radius is the blend radius of
// the nearest joint boundary (bending blends over about one limb radius on each side).
std::vector<std::vector<std::pair<int, double>>> skin(const BodyShape& shape, const TriMesh& m,
                                                      const std::vector<int>& owner) {
  const auto kids = children();
  const auto& J = shape.joints();
  const size_t n = m.v.size();
  std::vector<double> area(n, 0.0);
  for (const auto& t : m.f) {
    const double a = 0.5 * norm(cross(m.v[t[1]] - m.v[t[0]], m.v[t[2]] - m.v[t[0]]));
    for (int k = 0; k < 3; ++k) area[t[k]] += a / 3.0;
  }
  const auto nb = vertex_neighbours(m);
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<int> touched;
  std::vector<std::vector<std::pair<int, double>>> weights(n);
  for (size_t v = 0; v < n; ++v) {
    const int o = owner[v];
    int boundary = o;
    double best = o == 0 ? std::numeric_limits<double>::infinity() : norm(m.v[v] - J[o]);
    for (int c : kids[o])
      if (norm(m.v[v] - J[c]) < best) best = norm(m.v[v] - J[c]), boundary = c;
    const double r = blend_radius(boundary);
    std::array<double, kJoints> acc{};
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
    dist[v] = 0;
    touched.push_back(static_cast<int>(v));
    q.push({0.0, static_cast<int>(v)});
    while (!q.empty()) {
      const auto [d, u] = q.top();
      q.pop();
      if (d > dist[u]) continue;
      const double x = d / r;
      acc[owner[u]] += (1 - x * x) * (1 - x * x) * area[u];
      for (int w : nb[u]) {
        const double dw = d + norm(m.v[w] - m.v[u]);
        if (dw < r && dw < dist[w]) {
          if (dist[w] == std::numeric_limits<double>::infinity()) touched.push_back(w);
          dist[w] = dw;
          q.push({dw, w});
        }
      }
    }
    for (int u : touched) dist[u] = std::numeric_limits<double>::infinity();
    touched.clear();
    // At most four influences (what glTF skinning reads), none under 1%, summing to 1.
    std::vector<std::pair<int, double>> w;
    for (int j = 0; j < kJoints; ++j)
      if (acc[j] > 0) w.push_back({j, acc[j]});
    std::sort(w.begin(), w.end(),
              [](auto a, auto b) { return a.second != b.second ? a.second > b.second : a.first < b.first; });
    if (w.size() > 4) w.resize(4);
    double sum = 0;
    for (auto& [j, x] : w) sum += x;
    std::vector<std::pair<int, double>> kept;
    for (auto& [j, x] : w)
      if (x / sum >= 0.01) kept.push_back({j, x});
    sum = 0;
    for (auto& [j, x] : kept) sum += x;
    for (auto& [j, x] : kept) x /= sum;
    std::sort(kept.begin(), kept.end());
    weights[v] = std::move(kept);
  }
  return weights;
}

struct AnchorTarget {
  V3 origin, dir;
  std::vector<int> owners;  // joints whose surface may hold the anchor
};

// The 30 anchor targets of one hand (side 0 left, 1 right): a point on the bone or palm mid-plane and
// the palmar direction in which the anchor lies from it.
std::vector<AnchorTarget> anchor_targets(const BodyShape& shape, int side) {
  const auto& J = shape.joints();
  const int base = side == 0 ? body::kLeftHandFirstJoint : body::kRightHandFirstJoint;
  const int wrist = side == 0 ? body::kLeftWrist : body::kRightWrist;
  const double sx = side == 0 ? -1.0 : 1.0;  // the fingers point along sx * x
  const V3 palmar{0, 0, -1};
  auto seg_end = [&](int j) { return (j - base) % 3 == 2 ? shape.bone_end(j) : J[j + 1]; };
  std::vector<AnchorTarget> t;
  for (int digit : {4, 0, 1, 3, 2}) {  // thumb, index, middle, ring, pinky (skeleton order: i, m, p, r, t)
    const int j1 = base + 3 * digit;
    // The thumb's pad faces the fingers as well as the palm's side.
    const V3 toward = digit == 4 ? normalize(V3{0, -0.6, -1}) : palmar;
    for (int s = 0; s < 3; ++s) {
      const int j = j1 + s;
      const V3 a = J[j], b = seg_end(j), d = normalize(b - a);
      const V3 n = normalize(toward - d * dot(toward, d));
      t.push_back({a + (b - a) * (s == 2 ? 0.4 : 0.5), n, {j}});
      if (s == 2) t.push_back({b - d * 0.009, normalize(n + d * 0.5), {j}});
    }
  }
  // Palm points may lie on the thenar eminence, which the thumb's first bone owns.
  const V3 W = J[wrist];
  const int thumb1 = base + 12;
  for (double x : {0.080, 0.055, 0.030})
    for (double y : {0.022, 0.0, -0.025}) t.push_back({W + V3{sx * x, y, -0.001}, palmar, {wrist, thumb1}});
  t.push_back({W + V3{sx * 0.014, -0.005, -0.001}, palmar, {wrist, thumb1}});
  return t;
}

std::vector<int> pick_anchors(const BodyShape& shape, const TriMesh& m, const std::vector<int>& owner,
                              const std::vector<V3>& normal, int side) {
  std::vector<int> picked;
  for (const AnchorTarget& t : anchor_targets(shape, side)) {
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (size_t v = 0; v < m.v.size(); ++v) {
      if (std::find(t.owners.begin(), t.owners.end(), owner[v]) == t.owners.end()) continue;
      const V3 rel = m.v[v] - t.origin;
      if (dot(rel, t.dir) <= 0 || dot(normal[v], t.dir) < 0.5) continue;
      if (std::find(picked.begin(), picked.end(), int(v)) != picked.end()) continue;
      const double d = norm(cross(rel, t.dir));  // distance to the ray
      if (d < best_d) best_d = d, best = static_cast<int>(v);
    }
    HOI_CHECK(best >= 0, "no vertex for anchor ", kAnchorNames[picked.size()]);
    picked.push_back(best);
  }
  return picked;
}

// The closed penetration mesh of one hand: the body faces beyond the wrist, the wrist opening closed
// by a fan to a cap vertex, simplified to 1100 faces (spec 2.5) without moving any vertex.
body::HandMesh hand_mesh(const TriMesh& m, const std::vector<int>& hand_vertices) {
  std::vector<int> local(m.v.size(), -1);
  for (size_t i = 0; i < hand_vertices.size(); ++i) local[hand_vertices[i]] = static_cast<int>(i);
  TriMesh h;
  for (int v : hand_vertices) h.v.push_back(m.v[v]);
  std::vector<std::pair<int, int>> directed;
  for (const auto& t : m.f) {
    if (local[t[0]] < 0 || local[t[1]] < 0 || local[t[2]] < 0) continue;
    h.f.push_back({local[t[0]], local[t[1]], local[t[2]]});
    for (int k = 0; k < 3; ++k) directed.push_back({local[t[k]], local[t[(k + 1) % 3]]});
  }
  std::sort(directed.begin(), directed.end());
  std::vector<int> next(h.v.size(), -1);
  int boundary = 0;
  for (auto [a, b] : directed)
    if (!std::binary_search(directed.begin(), directed.end(), std::pair<int, int>{b, a})) {
      HOI_CHECK(next[a] < 0, "the hand's wrist opening is not a simple loop");
      next[a] = b, ++boundary;
    }
  std::vector<int> rim;
  int start = 0;
  while (next[start] < 0) ++start;
  for (int v = start; rim.empty() || v != start; v = next[v]) rim.push_back(v);
  HOI_CHECK(static_cast<int>(rim.size()) == boundary, "the hand's wrist opening is not one loop");
  const int cap = static_cast<int>(h.v.size());
  V3 c;
  for (int v : rim) c += h.v[v];
  h.v.push_back(c * (1.0 / double(rim.size())));
  for (int a : rim) h.f.push_back({next[a], a, cap});
  const std::string problem = closed_sphere_problem(h);
  HOI_CHECK(problem.empty(), "closed hand mesh: ", problem);

  SimplifyOptions opt;
  opt.locked.assign(h.v.size(), 0);
  for (int v : rim) opt.locked[v] = 1;
  opt.locked[cap] = 1;
  opt.target_faces = 1100;
  opt.min_quality = 0.1;
  const std::vector<int> kept = simplify(h, opt);
  HOI_CHECK(kept.back() == cap && closed_sphere_problem(h).empty(), "hand mesh simplification broke it");
  body::HandMesh out;
  for (size_t i = 0; i + 1 < kept.size(); ++i) out.vertices.push_back(hand_vertices[kept[i]]);
  for (int v : rim) out.rim.push_back(hand_vertices[v]);
  for (const auto& t : h.f) out.faces.insert(out.faces.end(), t.begin(), t.end());
  return out;
}

}  // namespace

body::BodyModel rig_body(const BodyShape& shape, const TriMesh& rest) {
  TriMesh m = rest;
  double floor = std::numeric_limits<double>::infinity();
  for (const V3& p : m.v) floor = std::min(floor, p.z);
  for (V3& p : m.v) p.z -= floor;
  // The shape's joints and primitives stay where they were; queries shift back by the floor offset.
  auto shape_point = [&](V3 p) { return V3{p.x, p.y, p.z + floor}; };
  std::vector<int> owner(m.v.size());
  for (size_t v = 0; v < m.v.size(); ++v) owner[v] = shape.owner(shape_point(m.v[v]));

  TriMesh shifted_back = m;
  for (V3& p : shifted_back.v) p = shape_point(p);
  const auto weights = skin(shape, shifted_back, owner);
  const std::vector<V3> normal = vertex_normals(m);

  body::BodyModel b;
  b.name = "builtin";
  for (const V3& p : m.v)
    for (int k = 0; k < 3; ++k) b.rest_vertices.push_back(static_cast<float>(p[k]));
  for (const auto& t : m.f) b.faces.insert(b.faces.end(), t.begin(), t.end());
  for (int j = 0; j < kJoints; ++j) {
    const V3 p = shape.joints()[j];
    b.rest_joints[3 * j] = static_cast<float>(p.x);
    b.rest_joints[3 * j + 1] = static_cast<float>(p.y);
    b.rest_joints[3 * j + 2] = static_cast<float>(p.z - floor);
  }
  b.skin_offsets.push_back(0);
  std::vector<int> main_joint(m.v.size());
  for (size_t v = 0; v < m.v.size(); ++v) {
    double best = -1;
    for (const auto& [j, w] : weights[v]) {
      b.skin_joints.push_back(j);
      b.skin_weights.push_back(static_cast<float>(w));
      if (w > best) best = w, main_joint[v] = j;
    }
    b.skin_offsets.push_back(static_cast<int32_t>(b.skin_joints.size()));
  }

  for (int side = 0; side < 2; ++side) {
    const int wrist = side == 0 ? body::kLeftWrist : body::kRightWrist;
    const double wx = shape.joints()[wrist].x, sx = side == 0 ? -1.0 : 1.0;
    std::vector<int> hand;
    for (size_t v = 0; v < m.v.size(); ++v)
      if (sx * (m.v[v].x - wx) >= -0.005) hand.push_back(static_cast<int>(v));
    b.hands[side] = hand_mesh(m, hand);
    b.parts[side == 0 ? body::Part::LeftHand : body::Part::RightHand].assign(hand.begin(), hand.end());
    const auto anchors = pick_anchors(shape, shifted_back, owner, normal, side);
    std::copy(anchors.begin(), anchors.end(), b.anchors.begin() + side * body::kAnchorsPerHand);
  }
  // The other parts by the strongest influence, as SMPL-X's segmentation follows its skinning.
  const std::vector<char> in_hand = [&] {
    std::vector<char> h(m.v.size(), 0);
    for (int side = 0; side < 2; ++side)
      for (int v : b.parts[side == 0 ? body::Part::LeftHand : body::Part::RightHand]) h[v] = 1;
    return h;
  }();
  for (size_t v = 0; v < m.v.size(); ++v) {
    const int j = main_joint[v];
    const int id = static_cast<int>(v);
    if (j == 0) b.parts[body::Part::Hips].push_back(id);
    if (j == 3) b.parts[body::Part::Spine].push_back(id);
    if (j == 6) b.parts[body::Part::Spine1].push_back(id);
    if (j == 9) b.parts[body::Part::Spine2].push_back(id);
    if (j == 16) b.parts[body::Part::LeftArm].push_back(id);
    if (j == 17) b.parts[body::Part::RightArm].push_back(id);
    if (!in_hand[v] && (j == 18 || j == 20 || j >= body::kLeftHandFirstJoint) && m.v[v].x < 0)
      b.parts[body::Part::LeftForeArm].push_back(id);
    if (!in_hand[v] && (j == 19 || j == 21 || j >= body::kLeftHandFirstJoint) && m.v[v].x > 0)
      b.parts[body::Part::RightForeArm].push_back(id);
  }
  b.validate();
  return b;
}

}  // namespace hoidini::body_gen
