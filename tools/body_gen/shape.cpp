#include "body_gen/shape.h"

#include <algorithm>
#include <limits>

namespace hoidini::body_gen {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Right-side joints; the left joint of each pair precedes it (body) or is 15 lower (fingers).
constexpr int kRHip = 2, kRKnee = 5, kRAnkle = 8, kRFoot = 11, kRCollar = 14, kRShoulder = 17, kRElbow = 19,
              kRWrist = 21, kRIndex = 37, kRMiddle = 40, kRPinky = 43, kRRing = 46, kRThumb = 49;

int mirror_joint(int j) {
  if (j < 0 || j == 0 || j == 3 || j == 6 || j == 9 || j == 12 || j == 15) return j;
  if (j >= body::kRightHandFirstJoint) return j - body::kHandJoints;
  if (j >= body::kLeftHandFirstJoint) return j + body::kHandJoints;
  for (int left : {1, 4, 7, 10, 13, 16, 18, 20}) {
    if (j == left) return j + 1;
    if (j == left + 1) return left;
  }
  return j;
}

Primitive mirrored(Primitive p) {
  p.a = mirror_x(p.a);
  p.b = mirror_x(p.b);
  p.owner = mirror_joint(p.owner);
  return p;
}

Primitive ellipsoid(V3 c, V3 semi, int owner) {
  return {Primitive::Kind::Ellipsoid, c, {}, semi, 0, 0, owner};
}
Primitive cone(V3 a, V3 b, double ra, double rb, int owner) {
  return {Primitive::Kind::RoundCone, a, b, {}, ra, rb, owner};
}
Primitive round_box(V3 c, V3 half, double r, int owner) {
  return {Primitive::Kind::RoundBox, c, {}, half, r, 0, owner};
}

// Quadratic smooth minimum: exactly min(a, b) once |a - b| >= k, never below min(a, b) - k/4.
double smin(double a, double b, double k) {
  if (k <= 0) return std::min(a, b);
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

struct Finger {
  int first;   // right-hand joint of the proximal segment
  V3 knuckle;  // proximal joint relative to the wrist
  V3 dir;      // pointing direction (rest: along +x, slightly fanned)
  std::array<double, 3> len;
  std::array<double, 4> radius;  // at the three joints and the tip centre
};

}  // namespace

double Primitive::distance(V3 p) const {
  switch (kind) {
    case Kind::Ellipsoid: {
      // Distance in the unit-sphere space scaled by the smallest semi-axis: a lower bound of the
      // true distance and 1-Lipschitz.
      const V3 q{(p.x - a.x) / half.x, (p.y - a.y) / half.y, (p.z - a.z) / half.z};
      return (norm(q) - 1.0) * std::min({half.x, half.y, half.z});
    }
    case Kind::RoundBox: {
      const V3 q{std::abs(p.x - a.x) - half.x, std::abs(p.y - a.y) - half.y, std::abs(p.z - a.z) - half.z};
      const V3 o{std::max(q.x, 0.0), std::max(q.y, 0.0), std::max(q.z, 0.0)};
      return norm(o) + std::min(std::max({q.x, q.y, q.z}), 0.0) - r1;
    }
    case Kind::RoundCone: {
      // Exact distance to the convex hull of two spheres (I. Quilez's rounded cone).
      const V3 ba = b - a, pa = p - a;
      const double l2 = dot(ba, ba), rr = r1 - r2, a2 = l2 - rr * rr, il2 = 1.0 / l2;
      const double y = dot(pa, ba), z = y - l2;
      const V3 w = pa * l2 - ba * y;
      const double x2 = dot(w, w), y2 = y * y * l2, z2 = z * z * l2;
      const double k = (rr > 0 ? 1.0 : rr < 0 ? -1.0 : 0.0) * rr * rr * x2;
      const double sz = z > 0 ? 1.0 : z < 0 ? -1.0 : 0.0, sy = y > 0 ? 1.0 : y < 0 ? -1.0 : 0.0;
      if (sz * a2 * z2 > k) return std::sqrt(x2 + z2) * il2 - r2;
      if (sy * a2 * y2 < k) return std::sqrt(x2 + y2) * il2 - r1;
      return (std::sqrt(x2 * a2 * il2) + y * rr) * il2 - r1;
    }
  }
  return kInf;
}

int BodyShape::leaf(const Primitive& p) {
  prims_.push_back(p);
  Node n;
  n.prim = static_cast<int>(prims_.size()) - 1;
  switch (p.kind) {
    case Primitive::Kind::Ellipsoid: {
      const double lo = std::min({p.half.x, p.half.y, p.half.z}),
                   hi = std::max({p.half.x, p.half.y, p.half.z});
      n.c = p.a, n.radius = hi, n.slope = lo / hi;  // (|q| - 1) * lo >= (|p - c| / hi - 1) * lo
      break;
    }
    case Primitive::Kind::RoundBox:
      n.c = p.a, n.radius = norm(p.half) + p.r1;
      break;
    case Primitive::Kind::RoundCone:
      n.c = (p.a + p.b) * 0.5, n.radius = norm(p.b - p.a) * 0.5 + std::max(p.r1, p.r2);
      break;
  }
  nodes_.push_back(n);
  return static_cast<int>(nodes_.size()) - 1;
}

int BodyShape::group(std::vector<std::pair<int, double>> kids) {
  Node n;
  V3 lo{kInf, kInf, kInf}, hi = -lo;
  for (const auto& [k, blend] : kids) {
    const Node& c = nodes_[k];
    for (int i = 0; i < 3; ++i) {
      lo[i] = std::min(lo[i], c.c[i] - c.radius);
      hi[i] = std::max(hi[i], c.c[i] + c.radius);
    }
  }
  n.c = (lo + hi) * 0.5;
  double blends = 0, margin = 0;
  n.slope = 1;
  for (const auto& [k, blend] : kids) {
    const Node& c = nodes_[k];
    n.radius = std::max(n.radius, norm(c.c - n.c) + c.radius);
    n.slope = std::min(n.slope, c.slope);
    margin = std::max(margin, c.margin);
    blends += blend * 0.25;
  }
  n.margin = margin + blends;
  n.kids = std::move(kids);
  nodes_.push_back(n);
  return static_cast<int>(nodes_.size()) - 1;
}

double BodyShape::lower_bound(int node, V3 p) const {
  const Node& n = nodes_[node];
  const double d = norm(p - n.c) - n.radius;
  return d > 0 ? n.slope * d - n.margin : -kInf;
}

double BodyShape::eval(int node, V3 p) const {
  const Node& n = nodes_[node];
  if (n.prim >= 0) return prims_[n.prim].distance(p);
  double f = eval(n.kids[0].first, p);
  for (size_t i = 1; i < n.kids.size(); ++i) {
    const auto [kid, k] = n.kids[i];
    // Skipping a child that cannot come within k of f leaves the value bit-identical.
    if (lower_bound(kid, p) >= f + k) continue;
    f = smin(f, eval(kid, p), k);
  }
  return f;
}

int BodyShape::owner(V3 p) const {
  int best = 0;
  double best_d = kInf;
  for (size_t i = 0; i < prims_.size(); ++i) {
    const double d = prims_[i].distance(p);
    if (d < best_d) best_d = d, best = static_cast<int>(i);
  }
  const int o = prims_[best].owner;
  if (o >= 0) return o;
  // The torso's blobs span several spine bones: each bone owns the height band above its joint.
  if (p.z >= joints_[9].z) return 9;
  if (p.z >= joints_[6].z) return 6;
  if (p.z >= joints_[3].z) return 3;
  return 0;
}

V3 BodyShape::bone_end(int joint) const {
  return ends_[joint];
}

BodyShape::BodyShape() {
  build();
}

// Dimensions in metres for an adult of about 1.70 m, arms horizontal, palms down, facing +y.
void BodyShape::build() {
  auto& J = joints_;
  auto both = [&](int right, V3 p) {
    J[right] = p;
    J[mirror_joint(right)] = mirror_x(p);
  };
  J[0] = {0, -0.005, 0.930};
  J[3] = {0, -0.015, 1.045};
  J[6] = {0, -0.010, 1.175};
  J[9] = {0, -0.005, 1.230};
  J[12] = {0, -0.020, 1.440};
  J[15] = {0, 0.000, 1.530};
  both(kRHip, {0.090, -0.005, 0.860});
  both(kRKnee, {0.098, 0.000, 0.490});
  both(kRAnkle, {0.105, -0.025, 0.085});
  both(kRFoot, {0.112, 0.105, 0.022});
  both(kRCollar, {0.075, -0.015, 1.370});
  both(kRShoulder, {0.175, -0.015, 1.400});
  both(kRElbow, {0.435, -0.020, 1.400});
  both(kRWrist, {0.685, -0.020, 1.400});
  const V3 W = J[kRWrist];

  const std::array<Finger, 4> fingers = {{
      {kRIndex,
       {0.090, 0.027, -0.002},
       normalize({1, 0.09, 0}),
       {0.040, 0.024, 0.019},
       {0.0095, 0.0085, 0.0075, 0.0068}},
      {kRMiddle, {0.094, 0.006, 0.000}, {1, 0, 0}, {0.044, 0.028, 0.020}, {0.0098, 0.0088, 0.0078, 0.0070}},
      {kRRing,
       {0.089, -0.014, -0.001},
       normalize({1, -0.07, 0}),
       {0.041, 0.026, 0.019},
       {0.0092, 0.0082, 0.0073, 0.0066}},
      {kRPinky,
       {0.081, -0.032, -0.003},
       normalize({1, -0.16, 0}),
       {0.033, 0.020, 0.017},
       {0.0082, 0.0073, 0.0065, 0.0060}},
  }};
  // Thumb: the base on the palm's front (+y) and palmar (-z) side, so that it can oppose.
  const V3 thumb_base = W + V3{0.020, 0.022, -0.012};
  const std::array<V3, 3> thumb_dir = {normalize({0.70, 0.62, -0.30}), normalize({0.80, 0.55, -0.15}),
                                       normalize({0.85, 0.50, -0.05})};
  const std::array<double, 3> thumb_len = {0.045, 0.032, 0.022};
  const std::array<double, 4> thumb_r = {0.0155, 0.0115, 0.0100, 0.0088};

  std::array<V3, body::kJoints> tips{};
  for (const Finger& f : fingers) {
    V3 p = W + f.knuckle;
    for (int s = 0; s < 3; ++s) {
      both(f.first + s, p);
      p = p + f.dir * f.len[s];
    }
    tips[f.first + 2] = p;
  }
  {
    V3 p = thumb_base;
    for (int s = 0; s < 3; ++s) {
      both(kRThumb + s, p);
      p = p + thumb_dir[s] * thumb_len[s];
    }
    tips[kRThumb + 2] = p;
  }

  // Bone ends of end joints: the head top, the toe tips, the finger tips (surface points).
  ends_ = J;
  ends_[15] = {0, 0.012, 1.704};
  auto both_end = [&](int right, V3 p) {
    ends_[right] = p;
    ends_[mirror_joint(right)] = mirror_x(p);
  };
  both_end(kRFoot, {0.115, 0.180, 0.020});
  for (const Finger& f : fingers) both_end(f.first + 2, tips[f.first + 2] + f.dir * f.radius[3]);
  both_end(kRThumb + 2, tips[kRThumb + 2] + thumb_dir[2] * thumb_r[3]);

  // Right-side parts are built as primitive lists and mirrored for the left.
  auto side_group = [&](bool left, const std::vector<std::pair<Primitive, double>>& parts) {
    std::vector<std::pair<int, double>> kids;
    for (const auto& [p, k] : parts) kids.push_back({leaf(left ? mirrored(p) : p), k});
    return group(std::move(kids));
  };

  auto hand = [&](bool left) {
    std::vector<std::pair<int, double>> kids;
    auto add = [&](const Primitive& p, double k) { kids.push_back({leaf(left ? mirrored(p) : p), k}); };
    add(round_box(W + V3{0.056, 0.000, -0.001}, {0.0355, 0.031, 0.004}, 0.0095, kRWrist), 0);
    add(ellipsoid(W + V3{0.006, 0, 0}, {0.028, 0.031, 0.019}, kRWrist), 0.012);
    add(ellipsoid(W + V3{0.038, -0.024, -0.007}, {0.032, 0.015, 0.010}, kRWrist), 0.010);
    add(ellipsoid(W + V3{0.036, 0.022, -0.012}, {0.030, 0.018, 0.013}, kRThumb), 0.010);
    // Thumb and fingers: segments meet in shared spheres (a plain union); each finger blends into the
    // palm but not into its neighbours, which keeps the gaps between them open.
    std::vector<std::pair<int, double>> thumb;
    {
      V3 p = thumb_base;
      for (int s = 0; s < 3; ++s) {
        const V3 q = p + thumb_dir[s] * thumb_len[s];
        const Primitive c = cone(p, q, thumb_r[s], thumb_r[s + 1], kRThumb + s);
        thumb.push_back({leaf(left ? mirrored(c) : c), 0});
        p = q;
      }
    }
    kids.push_back({group(std::move(thumb)), 0.008});
    std::vector<std::pair<int, double>> digits;
    for (const Finger& f : fingers) {
      V3 p = W + f.knuckle;
      for (int s = 0; s < 3; ++s) {
        const V3 q = p + f.dir * f.len[s];
        const Primitive c = cone(p, q, f.radius[s], f.radius[s + 1], f.first + s);
        digits.push_back({leaf(left ? mirrored(c) : c), 0});
        p = q;
      }
    }
    kids.push_back({group(std::move(digits)), 0.006});
    return group(std::move(kids));
  };

  auto arm = [&](bool left) {
    const V3 S = J[kRShoulder], E = J[kRElbow];
    const int g =
        side_group(left, {
                             {ellipsoid(S + V3{0.015, 0, 0.008}, {0.070, 0.055, 0.055}, kRShoulder), 0},
                             {cone(S, E, 0.050, 0.035, kRShoulder), 0.030},
                             {cone(E, W, 0.035, 0.025, kRElbow), 0.020},
                             {ellipsoid(E + V3{0.095, 0, 0.002}, {0.080, 0.040, 0.038}, kRElbow), 0.030},
                         });
    return group({{g, 0}, {hand(left), 0.012}});
  };

  auto leg = [&](bool left) {
    const V3 H = J[kRHip], K = J[kRKnee], A = J[kRAnkle];
    return side_group(left,
                      {
                          {cone(H, K, 0.086, 0.055, kRHip), 0},
                          {cone(K, A, 0.053, 0.034, kRKnee), 0.025},
                          {ellipsoid({0.100, -0.025, 0.360}, {0.053, 0.052, 0.105}, kRKnee), 0.030},
                          {ellipsoid(A, {0.034, 0.042, 0.040}, kRAnkle), 0.020},
                          {cone({0.105, -0.045, 0.038}, {0.110, 0.075, 0.028}, 0.036, 0.028, kRAnkle), 0.020},
                          {ellipsoid({0.112, 0.080, 0.030}, {0.044, 0.060, 0.030}, kRAnkle), 0.020},
                          {ellipsoid({0.115, 0.140, 0.020}, {0.043, 0.040, 0.020}, kRFoot), 0.015},
                      });
  };

  auto pair_group = [&](const Primitive& right, double k_between) {
    return std::pair<int, double>{group({{leaf(right), 0}, {leaf(mirrored(right)), 0}}), k_between};
  };
  const int torso = group({
      {leaf(ellipsoid({0, -0.010, 0.935}, {0.170, 0.110, 0.115}, -1)), 0},
      {leaf(ellipsoid({0, 0.005, 1.070}, {0.140, 0.095, 0.120}, -1)), 0.06},
      {leaf(ellipsoid({0, -0.005, 1.245}, {0.158, 0.105, 0.135}, -1)), 0.06},
      {leaf(cone({-0.06, -0.025, 1.36}, {0.06, -0.025, 1.36}, 0.065, 0.065, -1)), 0.05},
      pair_group(cone({0.040, -0.020, 1.375}, {0.165, -0.020, 1.395}, 0.058, 0.050, kRCollar), 0.04),
      pair_group(ellipsoid({0.070, 0.055, 1.270}, {0.070, 0.045, 0.065}, -1), 0.03),
      pair_group(ellipsoid({0.078, -0.055, 0.880}, {0.088, 0.068, 0.090}, -1), 0.03),
  });
  const int head = group({
      {leaf(ellipsoid({0, 0.012, 1.598}, {0.077, 0.094, 0.106}, 15)), 0},
      {leaf(ellipsoid({0, 0.035, 1.545}, {0.060, 0.068, 0.055}, 15)), 0.025},
      {leaf(ellipsoid({0, 0.078, 1.515}, {0.030, 0.025, 0.022}, 15)), 0.015},
      {leaf(cone({0, 0.098, 1.622}, {0, 0.121, 1.588}, 0.007, 0.010, 15)), 0.008},
      pair_group(ellipsoid({0.076, -0.002, 1.592}, {0.012, 0.022, 0.030}, 15), 0.006),
  });
  const int neck = leaf(cone({0, -0.020, 1.39}, {0, -0.005, 1.535}, 0.058, 0.050, 12));
  // The legs join the torso but not each other, which keeps the thighs apart below the crotch.
  const int legs = group({{leg(false), 0}, {leg(true), 0}});
  root_ =
      group({{torso, 0}, {neck, 0.03}, {head, 0.02}, {arm(false), 0.035}, {arm(true), 0.035}, {legs, 0.05}});

  // Axis-aligned bounds of the primitives (smooth unions only fill concave creases).
  lo_ = {kInf, kInf, kInf}, hi_ = -lo_;
  for (const Primitive& p : prims_) {
    V3 a = p.a, b = p.a, ext = p.half;
    if (p.kind == Primitive::Kind::RoundCone) b = p.b, ext = V3{1, 1, 1} * std::max(p.r1, p.r2);
    if (p.kind == Primitive::Kind::RoundBox) ext = p.half + V3{1, 1, 1} * p.r1;
    for (int i = 0; i < 3; ++i) {
      lo_[i] = std::min({lo_[i], a[i] - ext[i], b[i] - ext[i]});
      hi_[i] = std::max({hi_[i], a[i] + ext[i], b[i] + ext[i]});
    }
  }
}

}  // namespace hoidini::body_gen
