#include "body/smplx_loader.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include "geometry/simplify.h"
#include "geometry/topology.h"
#include "io/npz.h"
#include "io/json_file.h"
#include "nn/check.h"

namespace hoidini::body {

namespace {

using nlohmann::json;

// SMPL-X's 55-joint tree: 0-21 body, 22 jaw, 23-24 eyes (children of the head), 25-54 fingers.
constexpr std::array<int, kSmplxJoints> kSmplxParents = {
    -1, 0,  0,  0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  9,  9,  12, 13, 14, 16,
    17, 18, 19, 15, 15, 15, 20, 25, 26, 20, 28, 29, 20, 31, 32, 20, 34, 35, 20,
    37, 38, 21, 40, 41, 21, 43, 44, 21, 46, 47, 21, 49, 50, 21, 52, 53};
constexpr int kSmplxJaw = 22, kSmplxLeftEye = 23, kSmplxRightEye = 24;

// The SMPL-X joint of each of our 52 (skeleton.h): 0-21 are shared, 22-51 are SMPL-X 25-54.
constexpr int smplx_joint(int j) {
  return j < 22 ? j : j + 3;
}

static_assert([] {
  for (int j = 1; j < kJoints; ++j) {
    const int p = kSmplxParents[smplx_joint(j)];
    if ((p < 22 ? p : p - 3) != kParents[j]) return false;
  }
  return true;
}());

// A shape check with the file, the key, the actual and the expected shape in one line.
void expect_shape(const io::NpyArray& a, const std::vector<int64_t>& want, const std::string& want_str) {
  HOI_CHECK(a.shape == want, a.origin, " has shape ", a.shape_str(), "; expected ", want_str);
}


// json[key] as vertex ids in [0, num_vertices).
std::vector<int32_t> read_ids(const json& j, const std::string& path, const std::string& key,
                              int64_t num_vertices) {
  HOI_CHECK(j.is_object(), path, ": expected a JSON object of named id lists");
  const auto it = j.find(key);
  HOI_CHECK(it != j.end(), path, ": key '", key, "' is missing");
  HOI_CHECK(it->is_array(), path, ": key '", key, "' must be an array of integers");
  std::vector<int32_t> ids;
  ids.reserve(it->size());
  for (const auto& e : *it) {
    HOI_CHECK(e.is_number_integer(), path, ": key '", key, "' must be an array of integers");
    const int64_t v = e.get<int64_t>();
    HOI_CHECK(v >= 0 && v < num_vertices, path, ": key '", key, "': id ", v, " is out of range [0, ",
              num_vertices, ")");
    ids.push_back(static_cast<int32_t>(v));
  }
  return ids;
}

void expect_unique(std::vector<int32_t> ids, const std::string& path, const std::string& key) {
  std::sort(ids.begin(), ids.end());
  const auto dup = std::adjacent_find(ids.begin(), ids.end());
  HOI_CHECK(dup == ids.end(), path, ": key '", key, "': id ", dup == ids.end() ? 0 : *dup, " appears twice");
}

std::vector<int32_t> sorted_union(std::vector<int32_t> a, const std::vector<int32_t>& b) {
  a.insert(a.end(), b.begin(), b.end());
  std::sort(a.begin(), a.end());
  a.erase(std::unique(a.begin(), a.end()), a.end());
  return a;
}

// y = C x for the fixed frame change of kSmplxToBody.
std::array<double, 3> to_body(const double* x) {
  std::array<double, 3> y{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) y[r] += kSmplxToBody[r * 3 + c] * x[c];
  return y;
}

// Simplifies a closed hand mesh on the rest pose, keeping only original vertices: meshoptimizer
// collapses edges onto existing vertices, whose positions identify them again afterwards.
void simplify_hand(HandMesh& h, const std::vector<float>& rest, int target_faces, const std::string& origin) {
  geometry::Mesh m;
  for (int32_t v : h.vertices) m.vertices.insert(m.vertices.end(), &rest[3 * v], &rest[3 * v] + 3);
  std::array<double, 3> cap{};
  for (int32_t v : h.rim)
    for (int k = 0; k < 3; ++k) cap[k] += rest[3 * v + k] / static_cast<double>(h.rim.size());
  for (double c : cap) m.vertices.push_back(static_cast<float>(c));
  m.faces = h.faces;
  const geometry::SimplifyResult s = geometry::simplify(m, target_faces);

  auto key = [](const float* p) {
    return std::array<uint32_t, 3>{std::bit_cast<uint32_t>(p[0]), std::bit_cast<uint32_t>(p[1]),
                                   std::bit_cast<uint32_t>(p[2])};
  };
  std::map<std::array<uint32_t, 3>, int32_t> local_of;  // first local vertex at each exact position
  for (int32_t i = static_cast<int32_t>(m.num_vertices()); i-- > 0;) local_of[key(m.vertex(i))] = i;
  const int32_t old_cap = static_cast<int32_t>(h.vertices.size());
  std::vector<int32_t> old_local(s.mesh.num_vertices());
  for (int64_t i = 0; i < s.mesh.num_vertices(); ++i) {
    const auto it = local_of.find(key(s.mesh.vertex(i)));
    HOI_CHECK(it != local_of.end(), origin, ": the simplifier moved a vertex");
    old_local[i] = it->second;
  }
  // Surviving body vertices in their old order, the cap last again.
  std::vector<int32_t> order(old_local.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int32_t a, int32_t b) { return old_local[a] < old_local[b]; });
  std::vector<int32_t> new_local(old_local.size());
  HandMesh out;
  out.rim = h.rim;
  for (int32_t i : order) {
    if (old_local[i] == old_cap) continue;
    new_local[i] = static_cast<int32_t>(out.vertices.size());
    out.vertices.push_back(h.vertices[old_local[i]]);
  }
  for (int32_t i : order)
    if (old_local[i] == old_cap) new_local[i] = static_cast<int32_t>(out.vertices.size());
  for (int32_t f : s.mesh.faces) out.faces.push_back(new_local[f]);
  // meshoptimizer does not check the link condition, so a collapse can leave a non-manifold edge.
  const geometry::EdgeReport edges = geometry::check_edges(s.mesh);
  HOI_CHECK(edges.watertight(), origin, ": simplified to ", s.faces_after,
            " faces it is no longer watertight (", edges.str(),
            "); choose another SmplxOptions::hand_faces, or 0 to keep the hand unsimplified");
  h = std::move(out);
}

}  // namespace

HandMesh close_hand_mesh(const std::vector<int32_t>& body_faces, const std::vector<int32_t>& hand_vertices,
                         const std::string& origin) {
  std::unordered_map<int32_t, int32_t> local;  // body id -> index in hand_vertices
  for (int32_t v : hand_vertices) local.emplace(v, static_cast<int32_t>(local.size()));
  HOI_CHECK(local.size() == hand_vertices.size(), origin, ": the hand vertex set repeats a vertex");

  std::vector<int32_t> faces;  // local, before compaction
  for (size_t f = 0; f + 2 < body_faces.size(); f += 3) {
    const auto a = local.find(body_faces[f]), b = local.find(body_faces[f + 1]),
               c = local.find(body_faces[f + 2]);
    if (a != local.end() && b != local.end() && c != local.end())
      faces.insert(faces.end(), {a->second, b->second, c->second});
  }
  HOI_CHECK(!faces.empty(), origin, ": no body face lies inside the hand vertex set");

  // Keep only vertices some face uses, in the set's order.
  std::vector<int32_t> used(hand_vertices.size(), -1);
  for (int32_t i : faces) used[i] = 0;
  HandMesh h;
  for (size_t i = 0; i < used.size(); ++i)
    if (used[i] == 0) {
      used[i] = static_cast<int32_t>(h.vertices.size());
      h.vertices.push_back(hand_vertices[i]);
    }
  for (int32_t& i : faces) i = used[i];

  // Undirected edge -> the faces' directed uses; a boundary edge has exactly one.
  auto edge_key = [](int64_t a, int64_t b) { return std::min(a, b) << 32 | std::max(a, b); };
  std::unordered_map<int64_t, int> uses;
  for (size_t f = 0; f < faces.size(); f += 3)
    for (int k = 0; k < 3; ++k) ++uses[edge_key(faces[f + k], faces[f + (k + 1) % 3])];
  std::unordered_map<int32_t, int32_t> next;  // boundary edge a -> b in face order
  for (size_t f = 0; f < faces.size(); f += 3)
    for (int k = 0; k < 3; ++k) {
      const int32_t a = faces[f + k], b = faces[f + (k + 1) % 3];
      const int n = uses[edge_key(a, b)];
      HOI_CHECK(n <= 2, origin, ": edge (", std::min(h.vertices[a], h.vertices[b]), ", ",
                std::max(h.vertices[a], h.vertices[b]), ") is in ", n, " faces");
      if (n == 1)
        HOI_CHECK(next.emplace(a, b).second, origin, ": the wrist opening touches itself at vertex ",
                  h.vertices[a]);
    }
  HOI_CHECK(!next.empty(), origin, ": the hand surface has no wrist opening");

  // Walk the loop from its smallest vertex so the rim order does not depend on hashing.
  int32_t start = next.begin()->first;
  for (const auto& [a, b] : next) start = std::min(start, a);
  const int32_t cap = static_cast<int32_t>(h.vertices.size());
  int32_t a = start;
  do {
    const auto it = next.find(a);
    HOI_CHECK(it != next.end(), origin, ": the wrist opening is not a closed loop");
    h.rim.push_back(h.vertices[a]);
    faces.insert(faces.end(), {it->second, a, cap});  // traverses the rim edge against its face
    a = it->second;
  } while (a != start && h.rim.size() <= next.size());
  HOI_CHECK(a == start && h.rim.size() == next.size(), origin,
            ": the hand surface must have one opening, the wrist, but its ", next.size(),
            " boundary edges do not form one loop");
  h.faces = std::move(faces);
  return h;
}

BodyModel load_smplx(const SmplxPaths& paths, const SmplxOptions& options) {
  HOI_CHECK(options.hand_faces >= 0,
            "SMPL-X options: hand_faces must be >= 0 (0 keeps the hands unsimplified)");
  const io::NpzFile npz(paths.model);
  BodyModel m;
  m.name = paths.model;
  m.source_rotation = kSmplxToBody;

  const io::NpyArray vt = npz.get("v_template");
  HOI_CHECK(vt.shape.size() == 2 && vt.shape[1] == 3 && vt.shape[0] > 0, vt.origin, " has shape ",
            vt.shape_str(), "; expected (V, 3)");
  const int64_t nv = vt.shape[0];
  const std::vector<double> v_template = vt.values<double>();
  for (double x : v_template) HOI_CHECK(std::isfinite(x), vt.origin, " has a non-finite coordinate");

  const io::NpyArray f = npz.get("f");
  HOI_CHECK(f.shape.size() == 2 && f.shape[1] == 3 && f.shape[0] > 0, f.origin, " has shape ", f.shape_str(),
            "; expected (F, 3)");
  HOI_CHECK(f.is_integer(), f.origin, " holds ", io::npy_dtype_name(f.dtype),
            "; expected integer vertex ids");
  for (int64_t i : f.values<int64_t>())
    HOI_CHECK(i >= 0 && i < nv, f.origin, ": vertex id ", i, " is out of range [0, ", nv, ")");
  m.faces = f.values<int32_t>();

  const io::NpyArray kt = npz.get("kintree_table");
  expect_shape(kt, {2, kSmplxJoints}, "(2, 55)");
  HOI_CHECK(kt.is_integer(), kt.origin, " holds ", io::npy_dtype_name(kt.dtype), "; expected integers");
  const std::vector<int64_t> tree = kt.values<int64_t>();
  for (int j = 1; j < kSmplxJoints; ++j)
    HOI_CHECK(tree[j] == kSmplxParents[j], kt.origin, ": joint ", j, " has parent ", tree[j],
              "; the SMPL-X tree has ", kSmplxParents[j]);

  const io::NpyArray jr = npz.get("J_regressor");
  expect_shape(jr, {kSmplxJoints, nv}, "(55, " + std::to_string(nv) + ") (dense)");
  const io::NpyArray wt = npz.get("weights");
  expect_shape(wt, {nv, kSmplxJoints}, "(" + std::to_string(nv) + ", 55)");
  const io::NpyArray pd = npz.get("posedirs");
  expect_shape(pd, {nv, 3, (kSmplxJoints - 1) * 9}, "(" + std::to_string(nv) + ", 3, 486)");

  // Rest vertices and joints at beta = 0, in the body frame.
  m.rest_vertices.resize(3 * nv);
  for (int64_t v = 0; v < nv; ++v) {
    const auto p = to_body(&v_template[3 * v]);
    for (int k = 0; k < 3; ++k) m.rest_vertices[3 * v + k] = static_cast<float>(p[k]);
  }
  const std::vector<double> jreg = jr.values<double>();
  for (int j = 0; j < kJoints; ++j) {
    std::array<double, 3> joint{};
    const double* row = &jreg[smplx_joint(j) * nv];
    for (int64_t v = 0; v < nv; ++v)
      for (int k = 0; k < 3; ++k) joint[k] += row[v] * v_template[3 * v + k];
    const auto p = to_body(joint.data());
    for (int k = 0; k < 3; ++k) m.rest_joints[3 * j + k] = static_cast<float>(p[k]);
  }

  // Skinning: jaw and eye columns fold into the head, zero weights are not stored.
  const std::vector<double> w = wt.values<double>();
  m.skin_offsets.assign(1, 0);
  for (int64_t v = 0; v < nv; ++v) {
    const double* row = &w[v * kSmplxJoints];
    double sum = 0;
    for (int s = 0; s < kSmplxJoints; ++s) {
      HOI_CHECK(row[s] >= 0, wt.origin, ": vertex ", v, " has a negative weight for joint ", s);
      sum += row[s];
    }
    HOI_CHECK(std::abs(sum - 1) < 1e-4, wt.origin, ": the weights of vertex ", v, " sum to ", sum, ", not 1");
    for (int j = 0; j < kJoints; ++j) {
      double x = row[smplx_joint(j)];
      if (j == kHead) x += row[kSmplxJaw] + row[kSmplxLeftEye] + row[kSmplxRightEye];
      if (x == 0) continue;
      m.skin_joints.push_back(j);
      m.skin_weights.push_back(static_cast<float>(x));
    }
    m.skin_offsets.push_back(static_cast<int32_t>(m.skin_joints.size()));
  }

  // Pose blend shapes of our 51 non-root joints. In the body frame a local rotation is R' = C R C^T,
  // so (R - I) = C^T (R' - I) C and each offset is C times SMPL-X's:
  //   P'[v, a, (j, c, d)] = sum_{b, e, g} C[a, b] P[v, b, (j, e, g)] C[c, e] C[d, g].
  const std::vector<float> posedirs = pd.values<float>();
  const int64_t cols = (kJoints - 1) * 9, src_cols = (kSmplxJoints - 1) * 9;
  m.pose_dirs.assign(static_cast<size_t>(nv * 3 * cols), 0.0f);
  const auto& C = kSmplxToBody;
  for (int64_t v = 0; v < nv; ++v)
    for (int j = 1; j < kJoints; ++j) {
      const int64_t src_block = (smplx_joint(j) - 1) * 9, dst_block = (j - 1) * 9;
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          if (C[a * 3 + b] == 0) continue;
          const float* src = &posedirs[(v * 3 + b) * src_cols + src_block];
          float* dst = &m.pose_dirs[(v * 3 + a) * cols + dst_block];
          for (int c = 0; c < 3; ++c)
            for (int e = 0; e < 3; ++e) {
              if (C[c * 3 + e] == 0) continue;
              for (int d = 0; d < 3; ++d)
                for (int g = 0; g < 3; ++g)
                  if (C[d * 3 + g] != 0)
                    dst[c * 3 + d] += C[a * 3 + b] * src[e * 3 + g] * C[c * 3 + e] * C[d * 3 + g];
            }
        }
    }

  // Hand vertex ids (MANO order) and the contact anchors on them (spec 2.4).
  const json hand_json = io::read_json_file(paths.hand_ids);
  std::array<std::vector<int32_t>, 2> mano;
  for (int h = 0; h < 2; ++h) {
    const std::string key = h == 0 ? "left_hand" : "right_hand";
    mano[h] = read_ids(hand_json, paths.hand_ids, key, nv);
    HOI_CHECK(mano[h].size() == kManoVertices, paths.hand_ids, ": key '", key, "' has ", mano[h].size(),
              " ids; expected the ", kManoVertices, " MANO vertices");
    expect_unique(mano[h], paths.hand_ids, key);
  }
  const json anchor_json = io::read_json_file(paths.anchors);
  const std::vector<int32_t> anchor_idx =
      read_ids(anchor_json, paths.anchors, "anchor_indices", kManoVertices);
  HOI_CHECK(anchor_idx.size() == kAnchorsPerHand, paths.anchors, ": key 'anchor_indices' has ",
            anchor_idx.size(), " entries; expected ", kAnchorsPerHand);
  expect_unique(anchor_idx, paths.anchors, "anchor_indices");
  for (int h = 0; h < 2; ++h)
    for (int k = 0; k < kAnchorsPerHand; ++k) m.anchors[h * kAnchorsPerHand + k] = mano[h][anchor_idx[k]];

  // Parts; a body part may be listed under its SMPL-X name only once.
  const json seg = io::read_json_file(paths.segmentation);
  auto part = [&](const std::string& key) { return read_ids(seg, paths.segmentation, key, nv); };
  std::array<std::vector<int32_t>, 2> hand_sets;
  for (int h = 0; h < 2; ++h) {
    const std::string side = h == 0 ? "left" : "right";
    hand_sets[h] = sorted_union(part(side + "Hand"), part(side + "HandIndex1"));
  }
  m.parts[Part::LeftHand] = hand_sets[0];
  m.parts[Part::RightHand] = hand_sets[1];
  for (Part p : {Part::LeftForeArm, Part::RightForeArm, Part::LeftArm, Part::RightArm, Part::Hips,
                 Part::Spine, Part::Spine1, Part::Spine2}) {
    std::vector<int32_t> ids = part(part_name(p));
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    m.parts[p] = std::move(ids);
  }

  // Closed hand meshes for penetration (spec 2.5).
  for (int h = 0; h < 2; ++h) {
    const bool from_seg = options.hand_source == HandMeshSource::Segmentation;
    const std::string origin =
        (from_seg ? paths.segmentation : paths.hand_ids) + ": " + (h == 0 ? "left" : "right") + " hand mesh";
    m.hands[h] = close_hand_mesh(m.faces, from_seg ? hand_sets[h] : mano[h], origin);
    if (options.hand_faces > 0) simplify_hand(m.hands[h], m.rest_vertices, options.hand_faces, origin);
  }

  m.validate();
  return m;
}

}  // namespace hoidini::body
