#include "geometry/decimate.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "geometry/clean.h"
#include "nn/check.h"

namespace hoidini::geometry {

namespace {

// Symmetric 4x4 quadric as its upper triangle: a00 a01 a02 a03 a11 a12 a13 a22 a23 a33.
using Quadric = std::array<double, 10>;

Quadric plane_quadric(const Vec3d& n, double d, double w) {
  return {w * n[0] * n[0], w * n[0] * n[1], w * n[0] * n[2], w * n[0] * d, w * n[1] * n[1],
          w * n[1] * n[2], w * n[1] * d,    w * n[2] * n[2], w * n[2] * d, w * d * d};
}
void add(Quadric& a, const Quadric& b) {
  for (int i = 0; i < 10; ++i) a[i] += b[i];
}
double error(const Quadric& q, const Vec3d& p) {
  const double x = p[0], y = p[1], z = p[2];
  return q[0] * x * x + 2 * q[1] * x * y + 2 * q[2] * x * z + 2 * q[3] * x + q[4] * y * y + 2 * q[5] * y * z +
         2 * q[6] * y + q[7] * z * z + 2 * q[8] * z + q[9];
}
// The minimiser of q, when the 3x3 system is well conditioned.
bool minimiser(const Quadric& q, Vec3d* p) {
  const double a = q[0], b = q[1], c = q[2], d = q[4], e = q[5], f = q[7];
  const double det = a * (d * f - e * e) - b * (b * f - c * e) + c * (b * e - c * d);
  // det is the product of the eigenvalues, trace / 3 their mean: relative conditioning.
  const double mean = (a + d + f) / 3;
  if (!(det > 1e-3 * mean * mean * mean)) return false;
  const double rx = -q[3], ry = -q[6], rz = -q[8];
  (*p)[0] = (rx * (d * f - e * e) - b * (ry * f - rz * e) + c * (ry * e - rz * d)) / det;
  (*p)[1] = (a * (ry * f - rz * e) - rx * (b * f - c * e) + c * (b * rz - c * ry)) / det;
  (*p)[2] = (a * (d * rz - e * ry) - b * (b * rz - c * ry) + rx * (b * e - c * d)) / det;
  return true;
}
// The minimiser of q on segment [a, b] (q restricted to it is a parabola in t).
Vec3d best_on_segment(const Quadric& q, const Vec3d& a, const Vec3d& b) {
  const double e0 = error(q, a), e1 = error(q, b), em = error(q, 0.5 * (a + b));
  // e(t) = e0 + beta t + alpha t^2 through t = 0, 1/2, 1.
  const double alpha = 2 * (e0 + e1 - 2 * em), beta = e1 - e0 - alpha;
  const double t = alpha > 0 ? std::clamp(-beta / (2 * alpha), 0.0, 1.0) : (e1 < e0 ? 1.0 : 0.0);
  return a + t * (b - a);
}

// The length term orders the many zero-error collapses of flat regions shortest first, which
// keeps triangles there from degenerating into fans of slivers.
constexpr double kLengthWeight = 1e-3;
// Smallest 2 area / sum of squared edges of a new face (0.29 for an equilateral triangle): only
// near-degenerate faces are refused, which float rounding of the output could make degenerate. A
// stricter quality floor blocked most collapses of marching-tetrahedra meshes, full of slivers.
constexpr double kMinShape = 1e-5;
// Pass thresholds on the relative cost: the first, the growth per pass, and the last finite one.
constexpr double kFirstThreshold = 1e-7, kThresholdGrowth = 2.0, kLastThreshold = 1e6;

// Collapses edges in passes over the faces, each taking every valid collapse cheaper than the
// pass's threshold, the threshold doubling from pass to pass (as in Forstmann's "Fast Quadric Mesh
// Simplification"). It approximates the greedy cheapest-first order without a priority queue, at
// a fraction of the cost on the 10^5..10^6-face meshes marching tetrahedra produce.
class Decimator {
 public:
  explicit Decimator(const Mesh& m)
      : faces_(m.faces),
        alive_(m.num_faces(), 1),
        vf_(m.num_vertices()),
        q_(m.num_vertices(), Quadric{}),
        locked_(m.num_vertices(), 0),
        touched_(m.num_vertices(), -1) {
    for (int64_t v = 0; v < m.num_vertices(); ++v) pos_.push_back(to_d(m.vertex(v)));
    double area_sum = 0;
    for (int32_t f = 0; f < static_cast<int32_t>(m.num_faces()); ++f) {
      const int32_t* t = &faces_[3 * f];
      const Vec3d n2 = cross(pos_[t[1]] - pos_[t[0]], pos_[t[2]] - pos_[t[0]]);
      const double area = 0.5 * norm(n2);
      const Vec3d n = normalized(n2);
      const Quadric k = plane_quadric(n, -dot(n, pos_[t[0]]), area);
      for (int i = 0; i < 3; ++i) {
        add(q_[t[i]], k);
        vf_[t[i]].push_back(f);
      }
      area_sum += area;
    }
    area_ = area_sum / static_cast<double>(std::max<int64_t>(m.num_faces(), 1));
    alive_faces_ = m.num_faces();
    lock_boundary();
    cost_.resize(faces_.size());
    for (int32_t f = 0; f < static_cast<int32_t>(m.num_faces()); ++f) update_costs(f);
  }

  DecimateResult run(int64_t target) {
    DecimateResult r;
    r.faces_before = alive_faces_;
    double threshold = kFirstThreshold;
    for (int pass = 0; alive_faces_ > target; ++pass) {
      const int64_t before = alive_faces_;
      for (int32_t f = 0; f < static_cast<int32_t>(alive_.size()) && alive_faces_ > target; ++f) {
        for (int i = 0; i < 3 && alive_[f]; ++i) {
          const double cost = cost_[3 * f + i];  // first: a sequential read that rejects most edges
          if (cost >= threshold * area_ * area_) continue;
          const int32_t a = faces_[3 * f + i], b = faces_[3 * f + (i + 1) % 3];
          // One collapse per neighbourhood and pass keeps the coarsening even.
          if (locked_[a] || locked_[b] || touched_[a] == pass || touched_[b] == pass) continue;
          const int32_t u = std::min(a, b), v = std::max(a, b);
          Vec3d p;
          placement(u, v, &p);
          if (collapse(u, v, p, pass)) r.max_error = std::max(r.max_error, cost);
        }
      }
      if (std::isinf(threshold) && alive_faces_ == before) break;  // no valid collapse is left
      threshold =
          threshold < kLastThreshold ? threshold * kThresholdGrowth : std::numeric_limits<double>::infinity();
    }
    // Alive faces, their vertices renumbered in first-use order.
    std::vector<int32_t> id(pos_.size(), -1);
    for (int32_t f = 0; f < static_cast<int32_t>(alive_.size()); ++f) {
      if (!alive_[f]) continue;
      for (int i = 0; i < 3; ++i) {
        int32_t& v = id[faces_[3 * f + i]];
        if (v < 0) {
          v = static_cast<int32_t>(r.mesh.num_vertices());
          for (int k = 0; k < 3; ++k)
            r.mesh.vertices.push_back(static_cast<float>(pos_[faces_[3 * f + i]][k]));
        }
        r.mesh.faces.push_back(v);
      }
    }
    r.faces_after = r.mesh.num_faces();
    return r;
  }

 private:
  void lock_boundary() {
    std::vector<std::array<int32_t, 2>> edges;
    for (size_t f = 0; f < faces_.size() / 3; ++f)
      for (int i = 0; i < 3; ++i) {
        const int32_t a = faces_[3 * f + i], b = faces_[3 * f + (i + 1) % 3];
        edges.push_back({std::min(a, b), std::max(a, b)});
      }
    std::sort(edges.begin(), edges.end());
    for (size_t i = 0; i < edges.size();) {
      size_t j = i;
      while (j < edges.size() && edges[j] == edges[i]) ++j;
      if (j - i != 2) locked_[edges[i][0]] = locked_[edges[i][1]] = 1;  // boundary or non-manifold
      i = j;
    }
  }

  // Where collapsing (u, v) puts the merged vertex, and the quadric cost of doing so.
  double placement(int32_t u, int32_t v, Vec3d* out) const {
    Quadric q = q_[u];
    add(q, q_[v]);
    const Vec3d mid = 0.5 * (pos_[u] + pos_[v]);
    const double len2 = dot(pos_[u] - pos_[v], pos_[u] - pos_[v]);
    // The optimum, unless the quadric is (nearly) singular, as on flat or cylindrical patches, or
    // the optimum lies far from the edge: then the best point of the edge itself.
    if (!minimiser(q, out) || dot(*out - mid, *out - mid) > len2) *out = best_on_segment(q, pos_[u], pos_[v]);
    return std::max(error(q, *out), 0.0) + kLengthWeight * area_ * len2;
  }

  // The cached collapse costs of face f's edges.
  void update_costs(int32_t f) {
    Vec3d p;
    for (int i = 0; i < 3; ++i) {
      const int32_t a = faces_[3 * f + i], b = faces_[3 * f + (i + 1) % 3];
      cost_[3 * f + i] = placement(std::min(a, b), std::max(a, b), &p);
    }
  }

  // Vertices sharing an alive face with x, sorted, into `out`.
  void neighbours(int32_t x, std::vector<int32_t>& out) const {
    out.clear();
    for (int32_t f : vf_[x])
      for (int i = 0; i < 3; ++i)
        if (faces_[3 * f + i] != x) out.push_back(faces_[3 * f + i]);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  }

  // Whether the faces around x stay valid with x moved to p (those holding both u and v vanish):
  // none may flip, fold by more than ~78 degrees, or lose (almost) all its area.
  bool keeps_faces(int32_t x, int32_t other, const Vec3d& p) const {
    for (int32_t f : vf_[x]) {
      const int32_t* t = &faces_[3 * f];
      if (t[0] == other || t[1] == other || t[2] == other) continue;
      Vec3d a = pos_[t[0]], b = pos_[t[1]], c = pos_[t[2]];
      const Vec3d n_old = cross(b - a, c - a);
      (t[0] == x ? a : t[1] == x ? b : c) = p;
      const Vec3d n_new = cross(b - a, c - a);
      if (!(dot(n_old, n_new) > 0.2 * norm(n_old) * norm(n_new))) return false;
      const double e2 = dot(b - a, b - a) + dot(c - b, c - b) + dot(a - c, a - c);
      if (!(norm(n_new) > kMinShape * e2)) return false;
    }
    return true;
  }

  // Merges v into u at p if the mesh stays manifold and unfolded. vf_ lists alive faces only.
  bool collapse(int32_t u, int32_t v, const Vec3d& p, int pass) {
    neighbours(u, nu_);
    neighbours(v, nv_);
    common_.clear();
    std::set_intersection(nu_.begin(), nu_.end(), nv_.begin(), nv_.end(), std::back_inserter(common_));
    if (common_.size() != 2) return false;  // link condition
    if (!keeps_faces(u, v, p) || !keeps_faces(v, u, p)) return false;
    for (int32_t f : vf_[v]) {
      int32_t* t = &faces_[3 * f];
      if (t[0] == u || t[1] == u || t[2] == u) {
        alive_[f] = 0;
        --alive_faces_;
      } else {
        for (int i = 0; i < 3; ++i)
          if (t[i] == v) t[i] = u;
        vf_[u].push_back(f);
      }
    }
    for (int32_t w : common_) std::erase_if(vf_[w], [&](int32_t f) { return !alive_[f]; });
    std::erase_if(vf_[u], [&](int32_t f) { return !alive_[f]; });
    vf_[v].clear();
    pos_[u] = p;
    add(q_[u], q_[v]);
    for (int32_t g : vf_[u]) update_costs(g);  // only edges at u changed
    touched_[u] = pass;
    for (int32_t w : nv_) touched_[w] = pass;
    for (int32_t w : nu_) touched_[w] = pass;
    return true;
  }

  std::vector<int32_t> faces_;
  std::vector<uint8_t> alive_;
  std::vector<std::vector<int32_t>> vf_;  // alive faces of each vertex
  std::vector<Vec3d> pos_;
  std::vector<Quadric> q_;
  std::vector<double> cost_;  // [3 F]: collapse cost of edge (i, i + 1) of each face
  std::vector<uint8_t> locked_;
  std::vector<int> touched_;  // the last pass that changed a vertex's neighbourhood
  std::vector<int32_t> nu_, nv_, common_;
  int64_t alive_faces_ = 0;
  double area_ = 0;  // mean face area of the input: the scale of the costs
};

}  // namespace

DecimateResult decimate(const Mesh& m, int64_t target_faces) {
  HOI_CHECK(target_faces >= 4, "decimate: target face count ", target_faces, " < 4");
  m.validate();
  Mesh welded = m;
  clean(welded);
  return Decimator(welded).run(target_faces);
}

}  // namespace hoidini::geometry
