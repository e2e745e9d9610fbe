#include "support/loss_fixture.h"

#include "nn/check.h"

namespace hoidini::test {

losses::BodyLossVertices synthetic_layout(int32_t rows, const std::array<HandSpec, 2>& hands,
                                          const std::array<int32_t, 2>& offset, std::vector<int32_t> arms,
                                          std::vector<int32_t> torso) {
  losses::BodyLossVertices l;
  for (int32_t r = 0; r < rows; ++r) l.ids.push_back(r);
  for (int a = 0; a < 60; ++a) l.anchors[a] = a % rows;
  for (int h = 0; h < 2; ++h) {
    const HandSpec& s = hands[h];
    losses::HandRows& out = l.hands[h];
    const int32_t nv = static_cast<int32_t>(s.mesh.num_vertices());
    HOI_CHECK(offset[h] + nv <= rows, "synthetic_layout: hand ", h, " does not fit");
    std::vector<int32_t> local(nv);  // mesh vertex -> local index in the hand
    for (int32_t v = 0; v < nv; ++v) {
      if (v == s.cap_vertex) continue;
      local[v] = static_cast<int32_t>(out.vertices.size());
      out.vertices.push_back(offset[h] + v);
    }
    if (s.cap_vertex >= 0) local[s.cap_vertex] = static_cast<int32_t>(out.vertices.size());
    for (int32_t v : s.rim) out.rim.push_back(offset[h] + v);
    for (int32_t i : s.mesh.faces) out.faces.push_back(local[i]);
  }
  l.arms = std::move(arms);
  l.torso = std::move(torso);
  return l;
}

void place_mesh(std::vector<double>& verts, const geometry::Mesh& mesh, int32_t offset, const double* rot,
                const std::array<double, 3>& c) {
  for (int64_t v = 0; v < mesh.num_vertices(); ++v) {
    const float* p = mesh.vertex(v);
    for (int k = 0; k < 3; ++k)
      verts[3 * (offset + v) + k] = rot[3 * k] * p[0] + rot[3 * k + 1] * p[1] + rot[3 * k + 2] * p[2] + c[k];
  }
}

}  // namespace hoidini::test
