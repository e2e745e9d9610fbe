#include "geometry/isosurface.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <vector>

#include "nn/check.h"

namespace hoidini::geometry {

Grid grid_around(const Vec3d& lo, const Vec3d& hi, double step) {
  HOI_CHECK(step > 0, "grid_around: step ", step, " <= 0");
  Grid g;
  g.step = step;
  g.origin = lo - 2 * step * Vec3d{1, 1, 1};
  const auto count = [&](int k) { return static_cast<int>(std::ceil((hi[k] - lo[k]) / step)) + 5; };
  g.nx = count(0), g.ny = count(1), g.nz = count(2);
  return g;
}

namespace {

// Cube corner c has offset (c & 1, (c >> 1) & 1, (c >> 2) & 1). The six Kuhn tetrahedra are the
// paths 0 -> 7 that add one axis at a time.
constexpr int kTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                             {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

constexpr double kMinT = 1e-3;

class Extractor {
 public:
  Extractor(const Grid& g, const std::vector<double>& values) : g_(g), f_(values) {}

  Mesh run() {
    for (int k = 0; k + 1 < g_.nz; ++k)
      for (int j = 0; j + 1 < g_.ny; ++j)
        for (int i = 0; i + 1 < g_.nx; ++i) cube(i, j, k);
    return std::move(mesh_);
  }

 private:
  int64_t id(int i, int j, int k) const { return (int64_t(k) * g_.ny + j) * g_.nx + i; }
  Vec3d pos(int64_t v) const {
    const int64_t i = v % g_.nx, j = (v / g_.nx) % g_.ny, k = v / (int64_t(g_.nx) * g_.ny);
    return g_.origin + g_.step * Vec3d{double(i), double(j), double(k)};
  }
  bool in(int64_t v) const { return f_[v] < 0; }

  void cube(int i, int j, int k) {
    int64_t c[8];
    int n_in = 0;
    for (int b = 0; b < 8; ++b) {
      c[b] = id(i + (b & 1), j + ((b >> 1) & 1), k + ((b >> 2) & 1));
      n_in += in(c[b]);
    }
    if (n_in == 0 || n_in == 8) return;
    for (const auto& t : kTets) tet(c[t[0]], c[t[1]], c[t[2]], c[t[3]]);
  }

  // The surface vertex on grid edge (a, b), one per edge however many tetrahedra share it.
  int32_t edge_vertex(int64_t a, int64_t b) {
    if (a > b) std::swap(a, b);  // the same arithmetic from every side
    const uint64_t key =
        static_cast<uint64_t>(a) * static_cast<uint64_t>(f_.size()) + static_cast<uint64_t>(b);
    const auto [it, inserted] = edges_.emplace(key, static_cast<int32_t>(mesh_.num_vertices()));
    if (inserted) {
      const double t = std::clamp(f_[a] / (f_[a] - f_[b]), kMinT, 1 - kMinT);
      const Vec3d pa = pos(a), p = pa + t * (pos(b) - pa);
      for (int d = 0; d < 3; ++d) mesh_.vertices.push_back(static_cast<float>(p[d]));
    }
    return it->second;
  }

  // Adds triangle (x, y, z) facing from grid vertex `from_in` (inside) towards `to_out` (outside).
  void triangle(int32_t x, int32_t y, int32_t z, int64_t from_in, int64_t to_out) {
    const Vec3d px = to_d(mesh_.vertex(x));
    const Vec3d n = cross(to_d(mesh_.vertex(y)) - px, to_d(mesh_.vertex(z)) - px);
    if (dot(n, pos(to_out) - pos(from_in)) < 0) std::swap(y, z);
    mesh_.faces.insert(mesh_.faces.end(), {x, y, z});
  }

  void tet(int64_t a, int64_t b, int64_t c, int64_t d) {
    int64_t ins[4], outs[4];
    int ni = 0, no = 0;
    for (int64_t v : {a, b, c, d}) (in(v) ? ins[ni++] : outs[no++]) = v;
    if (ni == 0 || no == 0) return;
    if (ni == 1 || no == 1) {  // one corner cut off: a triangle
      const bool lone_in = ni == 1;
      const int64_t lone = lone_in ? ins[0] : outs[0];
      const int64_t* rest = lone_in ? outs : ins;
      const int32_t x = edge_vertex(lone, rest[0]), y = edge_vertex(lone, rest[1]),
                    z = edge_vertex(lone, rest[2]);
      triangle(x, y, z, lone_in ? lone : rest[0], lone_in ? rest[0] : lone);
      return;
    }
    // Two in, two out: a quad through edges (i0 o0), (i0 o1), (i1 o1), (i1 o0), in cyclic order,
    // split along its shorter diagonal.
    const int32_t q[4] = {edge_vertex(ins[0], outs[0]), edge_vertex(ins[0], outs[1]),
                          edge_vertex(ins[1], outs[1]), edge_vertex(ins[1], outs[0])};
    const auto dist2 = [&](int32_t u, int32_t v) {
      const Vec3d e = to_d(mesh_.vertex(u)) - to_d(mesh_.vertex(v));
      return dot(e, e);
    };
    if (dist2(q[0], q[2]) <= dist2(q[1], q[3])) {
      triangle(q[0], q[1], q[2], ins[0], outs[0]);
      triangle(q[0], q[2], q[3], ins[0], outs[0]);
    } else {
      triangle(q[0], q[1], q[3], ins[0], outs[0]);
      triangle(q[1], q[2], q[3], ins[0], outs[0]);
    }
  }

  const Grid& g_;
  const std::vector<double>& f_;
  Mesh mesh_;
  std::unordered_map<uint64_t, int32_t> edges_;
};

}  // namespace

namespace {

// Samples the field on the grid. With a distance bound, blocks of kBlock^3 cells far from the
// surface get their centre value instead: it has the sign of the field everywhere in the block,
// and only signs matter where no edge crosses the surface.
std::vector<double> sample(const std::function<double(const Vec3d&)>& field, const Grid& g,
                           bool distance_bound) {
  const int64_t n = int64_t(g.nx) * g.ny * g.nz;
  std::vector<double> f(n);
  const auto at = [&](double i, double j, double k) { return g.origin + g.step * Vec3d{i, j, k}; };
  if (!distance_bound) {
#pragma omp parallel for schedule(static)
    for (int k = 0; k < g.nz; ++k)
      for (int j = 0; j < g.ny; ++j)
        for (int i = 0; i < g.nx; ++i) f[(int64_t(k) * g.ny + j) * g.nx + i] = field(at(i, j, k));
    return f;
  }
  constexpr int kBlock = 8;
  const int bx = (g.nx - 2) / kBlock + 1, by = (g.ny - 2) / kBlock + 1, bz = (g.nz - 2) / kBlock + 1;
  const int64_t nb = int64_t(bx) * by * bz;
  const auto lo = [](int b, int n) { return std::min(b * kBlock, n - 1); };
  const auto hi = [](int b, int n) { return std::min((b + 1) * kBlock, n - 1); };
  std::vector<double> centre(nb);
  std::vector<uint8_t> active(nb);
#pragma omp parallel for schedule(static)
  for (int64_t b = 0; b < nb; ++b) {
    const int i = int(b % bx), j = int((b / bx) % by), k = int(b / (int64_t(bx) * by));
    const int i0 = lo(i, g.nx), i1 = hi(i, g.nx), j0 = lo(j, g.ny), j1 = hi(j, g.ny), k0 = lo(k, g.nz),
              k1 = hi(k, g.nz);
    centre[b] = field(at(0.5 * (i0 + i1), 0.5 * (j0 + j1), 0.5 * (k0 + k1)));
    const double radius =
        0.5 * g.step *
        std::sqrt(double((i1 - i0) * (i1 - i0) + (j1 - j0) * (j1 - j0) + (k1 - k0) * (k1 - k0)));
    active[b] = std::abs(centre[b]) <= radius + g.step;  // one step of margin for rounding
  }
  // Points of active blocks are sampled; the others take their (clamped) block's centre value.
  std::vector<uint8_t> exact(n, 0);
  for (int64_t b = 0; b < nb; ++b) {
    if (!active[b]) continue;
    const int i = int(b % bx), j = int((b / bx) % by), k = int(b / (int64_t(bx) * by));
    for (int kk = lo(k, g.nz); kk <= hi(k, g.nz); ++kk)
      for (int jj = lo(j, g.ny); jj <= hi(j, g.ny); ++jj)
        for (int ii = lo(i, g.nx); ii <= hi(i, g.nx); ++ii) exact[(int64_t(kk) * g.ny + jj) * g.nx + ii] = 1;
  }
#pragma omp parallel for schedule(dynamic, 1)
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const int64_t v = (int64_t(k) * g.ny + j) * g.nx + i;
        const int64_t b = (int64_t(std::min(k / kBlock, bz - 1)) * by + std::min(j / kBlock, by - 1)) * bx +
                          std::min(i / kBlock, bx - 1);
        f[v] = exact[v] ? field(at(i, j, k)) : centre[b];
      }
  return f;
}

}  // namespace

Mesh extract_isosurface(const std::function<double(const Vec3d&)>& field, const Grid& g,
                        bool distance_bound) {
  HOI_CHECK(g.step > 0 && g.nx >= 2 && g.ny >= 2 && g.nz >= 2, "extract_isosurface: invalid grid ", g.nx, "x",
            g.ny, "x", g.nz, " step ", g.step);
  const std::vector<double> f = sample(field, g, distance_bound);
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        const bool boundary = i == 0 || j == 0 || k == 0 || i == g.nx - 1 || j == g.ny - 1 || k == g.nz - 1;
        HOI_CHECK(!boundary || f[(int64_t(k) * g.ny + j) * g.nx + i] >= 0,
                  "extract_isosurface: the field is negative on the grid boundary at sample (", i, ", ", j,
                  ", ", k, ")");
      }
  return Extractor(g, f).run();
}

}  // namespace hoidini::geometry
