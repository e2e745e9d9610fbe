#include "body_gen/surface.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <unordered_map>

#include "nn/check.h"

namespace hoidini::body_gen {
namespace {

double spacing_at(double x, double coarse, const std::vector<FineInterval>& fine, double grade) {
  double h = coarse;
  for (const FineInterval& iv : fine) {
    const double d = x < iv.a ? iv.a - x : x > iv.b ? x - iv.b : 0.0;
    h = std::min(h, iv.fine + grade * d);
  }
  return h;
}

// Cube corners are numbered by bits (x, y, z); the Kuhn split into six tetrahedra along the main
// diagonal is the same in every cube, so neighbouring cubes' faces are split alike (conforming).
constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                             {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

double orient(V3 a, V3 b, V3 c, V3 d) {
  return dot(cross(b - a, c - a), d - a);
}

double quality(V3 a, V3 b, V3 c) {
  const double l = dot(b - a, b - a) + dot(c - b, c - b) + dot(a - c, a - c);
  return l > 0 ? 4.0 * std::sqrt(3.0) * 0.5 * norm(cross(b - a, c - a)) / l : 0.0;
}

struct Quadric {
  std::array<double, 10> q{};  // a11 a12 a13 a22 a23 a33 b1 b2 b3 c
  void add_plane(V3 n, double d, double w) {
    const double v[10] = {n.x * n.x, n.x * n.y, n.x * n.z, n.y * n.y, n.y * n.z,
                          n.z * n.z, n.x * d,   n.y * d,   n.z * d,   d * d};
    for (int i = 0; i < 10; ++i) q[i] += w * v[i];
  }
  double error(V3 p) const {
    return q[0] * p.x * p.x + 2 * q[1] * p.x * p.y + 2 * q[2] * p.x * p.z + q[3] * p.y * p.y +
           2 * q[4] * p.y * p.z + q[5] * p.z * p.z + 2 * (q[6] * p.x + q[7] * p.y + q[8] * p.z) + q[9];
  }
  Quadric& operator+=(const Quadric& o) {
    for (int i = 0; i < 10; ++i) q[i] += o.q[i];
    return *this;
  }
};

class Simplifier {
 public:
  Simplifier(TriMesh& m, const SimplifyOptions& opt) : m_(m), opt_(opt) {
    const size_t nv = m.v.size();
    vf_.resize(nv);
    stamp_.assign(nv, 0);
    alive_v_.assign(nv, 1);
    alive_f_.assign(m.f.size(), 1);
    quadric_.resize(nv);
    for (size_t i = 0; i < m.f.size(); ++i) {
      const auto& t = m.f[i];
      for (int k = 0; k < 3; ++k) vf_[t[k]].push_back(static_cast<int>(i));
      const V3 a = m.v[t[0]], b = m.v[t[1]], c = m.v[t[2]];
      const V3 n2 = cross(b - a, c - a);
      const double area2 = norm(n2);
      if (area2 <= 0) continue;
      const V3 n = n2 * (1.0 / area2);
      for (int k = 0; k < 3; ++k) quadric_[t[k]].add_plane(n, -dot(n, a), 0.5 * area2);
    }
    faces_ = static_cast<int64_t>(m.f.size());
  }

  std::vector<int> run() {
    for (const auto& t : m_.f)
      for (int k = 0; k < 3; ++k)
        if (t[k] < t[(k + 1) % 3]) push(t[k], t[(k + 1) % 3]);
    while (!heap_.empty() && (opt_.target_faces == 0 || faces_ > opt_.target_faces)) {
      const Candidate c = heap_.top();
      heap_.pop();
      if (!alive_v_[c.u] || !alive_v_[c.v] || stamp_[c.u] != c.su || stamp_[c.v] != c.sv) continue;
      // The cheaper direction first; the other one when that is not allowed.
      if (!locked(c.u) && allowed(c.u, c.v))
        collapse(c.u, c.v);
      else if (!locked(c.v) && allowed(c.v, c.u))
        collapse(c.v, c.u);
    }
    return compact();
  }

 private:
  struct Candidate {
    double cost;
    int u, v;
    uint32_t su, sv;
    bool operator<(const Candidate& o) const {  // a min-heap with a total order
      if (cost != o.cost) return cost > o.cost;
      if (u != o.u) return u > o.u;
      return v > o.v;
    }
  };

  bool locked(int u) const { return !opt_.locked.empty() && opt_.locked[u]; }

  std::vector<int> neighbours(int u) const {
    std::vector<int> n;
    for (int fi : vf_[u])
      for (int k = 0; k < 3; ++k)
        if (m_.f[fi][k] != u) n.push_back(m_.f[fi][k]);
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
    return n;
  }

  double cost(int u, int v) const {
    if (locked(u)) return std::numeric_limits<double>::infinity();
    Quadric q = quadric_[u];
    q += quadric_[v];
    const double l2 = dot(m_.v[u] - m_.v[v], m_.v[u] - m_.v[v]);
    // The length term orders collapses on flat parts (zero error) shortest first: even sampling.
    return q.error(m_.v[v]) + 1e-3 * l2 * l2;
  }

  // One candidate per edge, oriented so that u -> v is the cheaper collapse.
  void push(int u, int v) {
    double cu = cost(u, v), cv = cost(v, u);
    if (cv < cu) std::swap(u, v), std::swap(cu, cv);
    if (cu == std::numeric_limits<double>::infinity()) return;
    heap_.push({cu, u, v, stamp_[u], stamp_[v]});
  }

  bool allowed(int u, int v) const {
    std::vector<int> shared;
    for (int fi : vf_[u]) {
      const auto& t = m_.f[fi];
      if (t[0] == v || t[1] == v || t[2] == v) shared.push_back(fi);
    }
    if (shared.size() != 2) return false;
    std::vector<int> opposite;
    for (int fi : shared)
      for (int k = 0; k < 3; ++k)
        if (m_.f[fi][k] != u && m_.f[fi][k] != v) opposite.push_back(m_.f[fi][k]);
    for (int o : opposite)
      if (vf_[o].size() <= 3) return false;
    // Link condition: u and v share no neighbour besides the two opposite vertices.
    const std::vector<int> nu = neighbours(u), nv = neighbours(v);
    std::vector<int> common;
    std::set_intersection(nu.begin(), nu.end(), nv.begin(), nv.end(), std::back_inserter(common));
    if (common.size() != 2) return false;
    const V3 pv = m_.v[v];
    double worst_old = 1;
    for (int fi : vf_[u]) {
      const auto& t = m_.f[fi];
      worst_old = std::min(worst_old, quality(m_.v[t[0]], m_.v[t[1]], m_.v[t[2]]));
    }
    const double q_min = std::min(opt_.min_quality, worst_old);
    for (int fi : vf_[u]) {
      const auto& t = m_.f[fi];
      if (t[0] == v || t[1] == v || t[2] == v) continue;
      std::array<V3, 3> p = {m_.v[t[0]], m_.v[t[1]], m_.v[t[2]]};
      const V3 n_old = cross(p[1] - p[0], p[2] - p[0]);
      for (int k = 0; k < 3; ++k)
        if (t[k] == u) p[k] = pv;
      const V3 n_new = cross(p[1] - p[0], p[2] - p[0]);
      const double a_new = norm(n_new), a_old = norm(n_old);
      if (a_new <= 0) return false;
      if (a_old > 0 && dot(n_new, n_old) < 0.5 * a_new * a_old) return false;
      if (quality(p[0], p[1], p[2]) < q_min) return false;
    }
    if (opt_.max_edge) {
      for (int w : nu) {
        if (w == v) continue;
        const V3 pw = m_.v[w];
        if (norm(pw - pv) > opt_.max_edge((pw + pv) * 0.5)) return false;
      }
    }
    return true;
  }

  void collapse(int u, int v) {
    const std::vector<int> fu = vf_[u];
    for (int fi : fu) {
      auto& t = m_.f[fi];
      if (t[0] == v || t[1] == v || t[2] == v) {
        alive_f_[fi] = 0;
        --faces_;
        for (int k = 0; k < 3; ++k) {
          auto& l = vf_[t[k]];
          l.erase(std::find(l.begin(), l.end(), fi));
        }
      } else {
        for (int k = 0; k < 3; ++k)
          if (t[k] == u) t[k] = v;
        vf_[v].push_back(fi);
      }
    }
    vf_[u].clear();
    alive_v_[u] = 0;
    quadric_[v] += quadric_[u];
    ++stamp_[v];
    for (int w : neighbours(v)) push(v, w);
  }

  std::vector<int> compact() {
    std::vector<int> new_id(m_.v.size(), -1), old_id;
    std::vector<V3> v;
    for (size_t i = 0; i < m_.v.size(); ++i)
      if (alive_v_[i]) new_id[i] = static_cast<int>(v.size()), v.push_back(m_.v[i]), old_id.push_back(int(i));
    std::vector<std::array<int, 3>> f;
    for (size_t i = 0; i < m_.f.size(); ++i)
      if (alive_f_[i]) f.push_back({new_id[m_.f[i][0]], new_id[m_.f[i][1]], new_id[m_.f[i][2]]});
    m_.v = std::move(v);
    m_.f = std::move(f);
    return old_id;
  }

  TriMesh& m_;
  const SimplifyOptions& opt_;
  std::vector<std::vector<int>> vf_;
  std::vector<uint32_t> stamp_;
  std::vector<char> alive_v_, alive_f_;
  std::vector<Quadric> quadric_;
  std::priority_queue<Candidate> heap_;
  int64_t faces_ = 0;
};

}  // namespace

std::vector<double> axis_coords(double lo, double hi, double coarse, const std::vector<FineInterval>& fine,
                                double grade) {
  std::vector<double> c;
  if (lo == -hi) {
    std::vector<double> half = {0.0};
    while (half.back() < hi) half.push_back(half.back() + spacing_at(half.back(), coarse, fine, grade));
    for (size_t i = half.size() - 1; i > 0; --i) c.push_back(-half[i]);
    c.insert(c.end(), half.begin(), half.end());
    return c;
  }
  c.push_back(lo);
  while (c.back() < hi) c.push_back(c.back() + spacing_at(c.back(), coarse, fine, grade));
  return c;
}

TriMesh extract_surface(const Field& f, const Grid& g) {
  const int64_t nx = static_cast<int64_t>(g.c[0].size()), ny = static_cast<int64_t>(g.c[1].size()),
                nz = static_cast<int64_t>(g.c[2].size());
  HOI_CHECK(nx >= 2 && ny >= 2 && nz >= 2 && nx * ny * nz < (int64_t{1} << 32), "bad grid");
  auto node_pos = [&](int64_t i, int64_t j, int64_t k) { return V3{g.c[0][i], g.c[1][j], g.c[2][k]}; };
  std::vector<float> value(static_cast<size_t>(nx * ny * nz), std::numeric_limits<float>::quiet_NaN());
  auto node_value = [&](int64_t i, int64_t j, int64_t k) {
    float& v = value[static_cast<size_t>(i + nx * (j + ny * k))];
    if (std::isnan(v)) {
      v = static_cast<float>(f(node_pos(i, j, k)));
      if (v == 0.0f) v = 1e-12f;  // no node on the surface: keeps the level set a manifold
    }
    return v;
  };

  TriMesh m;
  std::unordered_map<uint64_t, int> edge_vertex;
  edge_vertex.reserve(1 << 21);
  auto vertex_on = [&](int64_t na, int64_t nb, V3 pa, V3 pb, float fa, float fb) {
    if (na > nb) std::swap(na, nb), std::swap(pa, pb), std::swap(fa, fb);
    const uint64_t key = (static_cast<uint64_t>(na) << 32) | static_cast<uint64_t>(nb);
    const auto [it, inserted] = edge_vertex.try_emplace(key, static_cast<int>(m.v.size()));
    if (inserted) {
      const double t = double(fa) / (double(fa) - double(fb));
      m.v.push_back(pa + (pb - pa) * t);
    }
    return it->second;
  };

  constexpr int64_t B = 8;  // cells per block side
  for (int64_t bk = 0; bk < nz - 1; bk += B)
    for (int64_t bj = 0; bj < ny - 1; bj += B)
      for (int64_t bi = 0; bi < nx - 1; bi += B) {
        const int64_t ei = std::min(bi + B, nx - 1), ej = std::min(bj + B, ny - 1),
                      ek = std::min(bk + B, nz - 1);
        const V3 lo = node_pos(bi, bj, bk), hi = node_pos(ei, ej, ek);
        // The field is 1-Lipschitz: no zero crossing in a block whose centre is farther than its
        // half diagonal from the surface.
        if (std::abs(f((lo + hi) * 0.5)) > 0.5 * norm(hi - lo) * 1.01 + 1e-6) continue;
        for (int64_t k = bk; k < ek; ++k)
          for (int64_t j = bj; j < ej; ++j)
            for (int64_t i = bi; i < ei; ++i) {
              int64_t id[8];
              V3 p[8];
              float fv[8];
              bool any_in = false, any_out = false;
              for (int c = 0; c < 8; ++c) {
                const int64_t ci = i + (c & 1), cj = j + ((c >> 1) & 1), ck = k + ((c >> 2) & 1);
                id[c] = ci + nx * (cj + ny * ck);
                p[c] = node_pos(ci, cj, ck);
                fv[c] = node_value(ci, cj, ck);
                (fv[c] > 0 ? any_out : any_in) = true;
              }
              if (!any_in || !any_out) continue;
              for (const auto& tet : kTets) {
                int pos[4], neg[4], np = 0, nn = 0;
                for (int c : tet) (fv[c] > 0 ? pos[np++] : neg[nn++]) = c;
                auto e = [&](int a, int b) { return vertex_on(id[a], id[b], p[a], p[b], fv[a], fv[b]); };
                if (np == 1 || np == 3) {
                  // One vertex alone on its side: a triangle on its three edges. It faces away from
                  // the inside, which fixes its order from the (non-degenerate) grid tetrahedron.
                  const int lone = np == 1 ? pos[0] : neg[0];
                  const int* o = np == 1 ? neg : pos;
                  const bool toward_lone = orient(p[o[0]], p[o[1]], p[o[2]], p[lone]) > 0;
                  const int a = e(lone, o[0]), b = e(lone, o[1]), c = e(lone, o[2]);
                  if (toward_lone == (np == 1))
                    m.f.push_back({a, b, c});
                  else
                    m.f.push_back({a, c, b});
                } else if (np == 2) {
                  const int a = e(pos[0], neg[0]), b = e(pos[0], neg[1]), c = e(pos[1], neg[1]),
                            d = e(pos[1], neg[0]);
                  const V3 out = p[pos[0]] + p[pos[1]] - p[neg[0]] - p[neg[1]];
                  if (dot(cross(p[neg[1]] - p[neg[0]], p[pos[1]] - p[pos[0]]), out) > 0) {
                    m.f.push_back({a, b, c});
                    m.f.push_back({a, c, d});
                  } else {
                    m.f.push_back({a, d, c});
                    m.f.push_back({a, c, b});
                  }
                }
              }
            }
      }
  return m;
}

std::vector<int> simplify(TriMesh& m, const SimplifyOptions& opt) {
  return Simplifier(m, opt).run();
}

std::vector<V3> vertex_normals(const TriMesh& m) {
  std::vector<V3> n(m.v.size());
  for (const auto& t : m.f) {
    const V3 c = cross(m.v[t[1]] - m.v[t[0]], m.v[t[2]] - m.v[t[0]]);
    for (int k = 0; k < 3; ++k) n[t[k]] += c;
  }
  for (V3& x : n) x = normalize(x);
  return n;
}

std::vector<std::vector<int>> vertex_neighbours(const TriMesh& m) {
  std::vector<std::vector<int>> nb(m.v.size());
  for (const auto& t : m.f)
    for (int k = 0; k < 3; ++k) {
      nb[t[k]].push_back(t[(k + 1) % 3]);
      nb[t[k]].push_back(t[(k + 2) % 3]);
    }
  for (auto& l : nb) {
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
  }
  return nb;
}

void relax(TriMesh& m, const Field& f, int iterations) {
  const auto nb = vertex_neighbours(m);
  for (int it = 0; it < iterations; ++it) {
    const std::vector<V3> n = vertex_normals(m);
    std::vector<V3> next(m.v.size());
    for (size_t i = 0; i < m.v.size(); ++i) {
      V3 c;
      for (int w : nb[i]) c += m.v[w];
      V3 d = c * (1.0 / double(nb[i].size())) - m.v[i];
      d -= n[i] * dot(d, n[i]);
      V3 p = m.v[i] + d * 0.5;
      for (int s = 0; s < 3; ++s) {
        constexpr double h = 1e-5;
        const double fp = f(p);
        V3 g;
        for (int a = 0; a < 3; ++a) {
          V3 x = p, y = p;
          x[a] += h;
          y[a] -= h;
          g[a] = (f(x) - f(y)) / (2 * h);
        }
        const double g2 = dot(g, g);
        if (g2 > 0) p -= g * (fp / g2);
      }
      next[i] = p;
    }
    m.v = std::move(next);
  }
}

std::string closed_sphere_problem(const TriMesh& m) {
  std::vector<uint64_t> directed;
  directed.reserve(3 * m.f.size());
  for (const auto& t : m.f)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = static_cast<uint32_t>(t[k]), b = static_cast<uint32_t>(t[(k + 1) % 3]);
      if (a == b) return "a degenerate face";
      directed.push_back(uint64_t{a} << 32 | b);
    }
  std::sort(directed.begin(), directed.end());
  if (std::adjacent_find(directed.begin(), directed.end()) != directed.end())
    return "an edge traversed twice the same way";
  for (uint64_t e : directed)
    if (!std::binary_search(directed.begin(), directed.end(), (e << 32) | (e >> 32))) return "an open edge";
  const int64_t euler = int64_t(m.v.size()) - int64_t(directed.size() / 2) + int64_t(m.f.size());
  if (euler != 2) return "Euler characteristic " + std::to_string(euler) + ", not 2";
  return "";
}

double signed_volume(const TriMesh& m) {
  double vol = 0;
  for (const auto& t : m.f) vol += dot(m.v[t[0]], cross(m.v[t[1]], m.v[t[2]]));
  return vol / 6.0;
}

}  // namespace hoidini::body_gen
