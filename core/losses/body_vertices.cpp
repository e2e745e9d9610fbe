#include "losses/body_vertices.h"

#include <algorithm>

#include "nn/check.h"

namespace hoidini::losses {

namespace {

std::vector<int32_t> union_of(const body::BodyModel& m, std::initializer_list<body::Part> parts) {
  std::vector<int32_t> ids;
  for (body::Part p : parts) {
    const auto it = m.parts.find(p);
    HOI_CHECK(it != m.parts.end(), m.name, ": part ", body::part_name(p), " is missing");
    ids.insert(ids.end(), it->second.begin(), it->second.end());
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

}  // namespace

BodyLossVertices body_loss_vertices(const body::BodyModel& m) {
  using body::Part;
  // HoiAboveTableLoss lists rightHand twice (spec 16.9): here every vertex counts once.
  const std::vector<int32_t> arms = union_of(m, {Part::LeftHand, Part::RightHand, Part::LeftForeArm,
                                                 Part::RightForeArm, Part::LeftArm, Part::RightArm});
  const std::vector<int32_t> torso = union_of(m, {Part::Hips, Part::Spine, Part::Spine1, Part::Spine2});

  BodyLossVertices out;
  out.ids.insert(out.ids.end(), m.anchors.begin(), m.anchors.end());
  for (const body::HandMesh& h : m.hands) {
    out.ids.insert(out.ids.end(), h.vertices.begin(), h.vertices.end());
    out.ids.insert(out.ids.end(), h.rim.begin(), h.rim.end());
  }
  out.ids.insert(out.ids.end(), arms.begin(), arms.end());
  out.ids.insert(out.ids.end(), torso.begin(), torso.end());
  std::sort(out.ids.begin(), out.ids.end());
  out.ids.erase(std::unique(out.ids.begin(), out.ids.end()), out.ids.end());
  for (int32_t v : out.ids)
    HOI_CHECK(v >= 0 && v < m.num_vertices(), m.name, ": loss vertex ", v, " out of range");

  const auto row = [&](int32_t v) {
    return static_cast<int32_t>(std::lower_bound(out.ids.begin(), out.ids.end(), v) - out.ids.begin());
  };
  const auto rows = [&](const std::vector<int32_t>& ids) {
    std::vector<int32_t> r(ids.size());
    std::transform(ids.begin(), ids.end(), r.begin(), row);
    return r;
  };
  for (int a = 0; a < body::kAnchors; ++a) out.anchors[a] = row(m.anchors[a]);
  for (int h = 0; h < 2; ++h) {
    const body::HandMesh& src = m.hands[h];
    out.hands[h].vertices = rows(src.vertices);
    out.hands[h].rim = rows(src.rim);
    out.hands[h].faces = src.faces;
    HOI_CHECK(!src.rim.empty() && src.faces.size() % 3 == 0, m.name, ": hand mesh ", h, " is malformed");
  }
  out.arms = rows(arms);
  out.torso = rows(torso);
  return out;
}

}  // namespace hoidini::losses
