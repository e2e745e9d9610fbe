#include "geometry/topology.h"

#include <algorithm>
#include <vector>

#include "nn/check.h"

namespace hoidini::geometry {

std::string EdgeReport::str() const {
  return detail::concat(edges, " edges, ", boundary_edges, " boundary, ", non_manifold_edges,
                        " non-manifold, ", misoriented_edges, " misoriented, ", degenerate_faces,
                        " degenerate faces");
}

EdgeReport check_edges(const Mesh& m) {
  // Each directed edge a->b becomes (undirected key, direction bit); sorting groups the uses of an edge.
  std::vector<uint64_t> uses;
  uses.reserve(m.faces.size());
  EdgeReport r;
  for (int64_t f = 0; f < m.num_faces(); ++f) {
    const int32_t* t = m.face(f);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      ++r.degenerate_faces;
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      const uint64_t a = static_cast<uint32_t>(t[k]), b = static_cast<uint32_t>(t[(k + 1) % 3]);
      const uint64_t lo = std::min(a, b), hi = std::max(a, b);
      uses.push_back((lo << 33) | (hi << 1) | (a < b ? 1u : 0u));
    }
  }
  std::sort(uses.begin(), uses.end());
  for (size_t i = 0; i < uses.size();) {
    size_t j = i, forward = 0;
    for (; j < uses.size() && (uses[j] >> 1) == (uses[i] >> 1); ++j) forward += uses[j] & 1;
    const size_t n = j - i;
    ++r.edges;
    if (n == 1)
      ++r.boundary_edges;
    else if (n > 2)
      ++r.non_manifold_edges;
    else if (forward != 1)
      ++r.misoriented_edges;
    i = j;
  }
  return r;
}

}  // namespace hoidini::geometry
