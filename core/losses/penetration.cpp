#include "losses/penetration.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <utility>

#include "geometry/vec.h"
#include "nn/check.h"

namespace hoidini::losses {

namespace {

using geometry::Bounds;
using geometry::ClosestPoint;
using geometry::Mesh;
using geometry::Scene;
using geometry::Vec3d;
using geometry::Vec3f;

// Point i of a hand in one frame: a vertex row, or the cap at the mean of the rim rows.
template <class T>
void hand_point(T* out, const T* frame_verts, const HandRows& h, int32_t i) {
  if (i < static_cast<int32_t>(h.vertices.size())) {
    const T* v = frame_verts + 3 * int64_t(h.vertices[i]);
    for (int c = 0; c < 3; ++c) out[c] = v[c];
    return;
  }
  T s[3] = {T(0), T(0), T(0)};
  for (int32_t r : h.rim)
    for (int c = 0; c < 3; ++c) s[c] += frame_verts[3 * int64_t(r) + c];
  for (int c = 0; c < 3; ++c) out[c] = s[c] / T(h.rim.size());
}

// Adds g to point i's gradient (the cap's is shared by the rim vertices).
template <class T>
void add_to_point(T* frame_grad, const HandRows& h, int32_t i, const double* g) {
  if (i < static_cast<int32_t>(h.vertices.size())) {
    T* d = frame_grad + 3 * int64_t(h.vertices[i]);
    for (int c = 0; c < 3; ++c) d[c] += T(g[c]);
    return;
  }
  const double w = 1.0 / double(h.rim.size());
  for (int32_t r : h.rim)
    for (int c = 0; c < 3; ++c) frame_grad[3 * int64_t(r) + c] += T(w * g[c]);
}

void check_inputs(const nn::Shape& verts, const nn::Shape& rot, const nn::Shape& trans, int64_t rows) {
  HOI_CHECK(verts.rank == 4 && verts[2] == rows && verts[3] == 3, "hand penetration: vertices ", verts.str(),
            " are not [B, F, ", rows, ", 3] (the loss subset)");
  check_shape(rot, {verts[0], verts[1], 3, 3}, "hand penetration obj_rot");
  check_shape(trans, {verts[0], verts[1], 3}, "hand penetration obj_trans");
}

}  // namespace

std::array<int, 2> pair_hands(PenetrationPair pair) {
  switch (pair) {
    case PenetrationPair::LeftInObject:
      return {0, -1};
    case PenetrationPair::RightInObject:
      return {1, -1};
    case PenetrationPair::LeftInRight:
      return {0, 1};
    case PenetrationPair::RightInLeft:
      return {1, 0};
    case PenetrationPair::ObjectInLeft:
      return {-1, 0};
    case PenetrationPair::ObjectInRight:
      return {-1, 1};
  }
  HOI_FAIL("hand penetration: unknown direction");
}

HandPenetration::HandPenetration(const BodyLossVertices& layout, Mesh object)
    : hands_(layout.hands),
      rows_(layout.size()),
      object_(std::move(object)),
      bounds_(geometry::bounds(object_.mesh())) {
  for (const HandRows& h : hands_)
    HOI_CHECK(!h.vertices.empty() && !h.rim.empty() && !h.faces.empty(),
              "hand penetration: a hand mesh is empty");
  // A cell is wholly on one side when its centre is farther from the surface than the cell's
  // half-diagonal: no point of it can reach the surface.
  const geometry::Vec3d size = bounds_.size();
  cell_ = float(std::max({size[0], size[1], size[2]}) / kGridCells);
  HOI_CHECK(cell_ > 0, "hand penetration: the object is flat");
  for (int c = 0; c < 3; ++c) dims_[c] = std::max(1, int32_t(std::ceil(size[c] / cell_)));
  const int64_t n = int64_t(dims_[0]) * dims_[1] * dims_[2];
  std::vector<float> centres(static_cast<size_t>(3 * n)), sd(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) {
    const int64_t idx[3] = {i % dims_[0], (i / dims_[0]) % dims_[1], i / (int64_t(dims_[0]) * dims_[1])};
    for (int c = 0; c < 3; ++c) centres[3 * i + c] = bounds_.lo[c] + (float(idx[c]) + 0.5f) * cell_;
  }
  object_.signed_distances({centres.data(), {n, 3}}, {sd.data(), {n}});
  const float half_diagonal = 0.5f * std::sqrt(3.0f) * cell_ * (1 + 1e-4f);
  cells_.resize(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) cells_[i] = std::abs(sd[i]) > half_diagonal ? (sd[i] < 0 ? 1 : 0) : 2;
}

bool HandPenetration::inside_object(const Vec3f& q) const {
  if (!bounds_.contains(q.data())) return false;
  int64_t cell = 0;
  for (int c = 2; c >= 0; --c) {
    const int32_t k = std::clamp(int32_t((q[c] - bounds_.lo[c]) / cell_), 0, dims_[c] - 1);
    cell = cell * dims_[c] + k;
  }
  return cells_[cell] == 2 ? object_.inside(q) : cells_[cell] == 1;
}

template <class T>
PenetrationSelection HandPenetration::select(CView<T> verts, CView<T> obj_rot, CView<T> obj_trans) const {
  check_inputs(verts.shape, obj_rot.shape, obj_trans.shape, rows_);
  const int64_t batch = verts.shape[0], frames = verts.shape[1], n = verts.shape[2];
  std::vector<std::vector<PenetrationHit>> per_item(static_cast<size_t>(batch * frames));
#pragma omp parallel
  {
    std::array<std::vector<float>, 2> pts;  // the hands' points of one frame, float for Embree
    for (int h = 0; h < 2; ++h) pts[h].resize(static_cast<size_t>(3 * hands_[h].num_points()));
    std::vector<float> obj_world(static_cast<size_t>(3 * object_.mesh().num_vertices()));
#pragma omp for schedule(dynamic)
    for (int64_t item = 0; item < batch * frames; ++item) {
      const T* fv = verts.data + item * n * 3;
      for (int h = 0; h < 2; ++h) {
        const HandRows& hr = hands_[h];
        T p[3];
        for (int32_t i = 0; i < hr.num_points(); ++i) {
          hand_point(p, fv, hr, i);
          for (int c = 0; c < 3; ++c) pts[h][3 * i + c] = float(p[c]);
        }
      }
      std::vector<PenetrationHit>& hits = per_item[item];
      const auto record = [&](PenetrationPair pair, int32_t i, const ClosestPoint& cp) {
        PenetrationHit hit;
        hit.sample = static_cast<int32_t>(item / frames);
        hit.frame = static_cast<int32_t>(item % frames);
        hit.pair = pair;
        hit.point = i;
        hit.face = cp.face;
        for (int k = 0; k < 3; ++k) hit.bary[k] = cp.bary[k];
        hits.push_back(hit);
      };
      // Hands in the object, queried in the object's rest frame: p_rest = R^T (p - t).
      const T* r = obj_rot.data + 9 * item;
      const T* t = obj_trans.data + 3 * item;
      for (int h = 0; h < 2; ++h)
        for (int32_t i = 0; i < hands_[h].num_points(); ++i) {
          const Vec3f q = geometry::to_f(geometry::rest_point(r, t, pts[h].data() + 3 * i));
          if (!inside_object(q)) continue;
          record(h == 0 ? PenetrationPair::LeftInObject : PenetrationPair::RightInObject, i,
                 object_.closest_point(q));
        }
      // Points in a hand (the other hand's, the object's): the hand's BVH only when some point falls
      // in its bounding box.
      const Mesh& obj = object_.mesh();
      for (int64_t i = 0; i < obj.num_vertices(); ++i) {
        const Vec3d w = geometry::posed_point(r, t, obj.vertex(i));
        for (int c = 0; c < 3; ++c) obj_world[3 * i + c] = float(w[c]);
      }
      for (int h = 0; h < 2; ++h) {
        const Bounds box = geometry::bounds_of(pts[h].data(), int64_t(pts[h].size() / 3));
        std::optional<Scene> hand_scene;
        const auto test = [&](const float* p, PenetrationPair pair, int32_t i) {
          if (!box.contains(p)) return;
          if (!hand_scene) {
            Mesh m;
            m.vertices = pts[h];
            m.faces = hands_[h].faces;
            hand_scene.emplace(std::move(m));
          }
          const Vec3f q{p[0], p[1], p[2]};
          if (hand_scene->inside(q)) record(pair, i, hand_scene->closest_point(q));
        };
        const int other = 1 - h;
        for (int32_t i = 0; i < hands_[other].num_points(); ++i)
          test(pts[other].data() + 3 * i, other == 0 ? PenetrationPair::LeftInRight : PenetrationPair::RightInLeft, i);
        for (int32_t i = 0; i < static_cast<int32_t>(obj.num_vertices()); ++i)
          test(obj_world.data() + 3 * i, h == 0 ? PenetrationPair::ObjectInLeft : PenetrationPair::ObjectInRight, i);
      }
      // The hits by (sample, frame, pair), the order evaluate() reduces in.
      std::stable_sort(hits.begin(), hits.end(),
                       [](const PenetrationHit& x, const PenetrationHit& y) { return x.pair < y.pair; });
    }
  }
  PenetrationSelection sel;
  sel.batch = batch;
  sel.frames = frames;
  for (const auto& v : per_item) sel.hits.insert(sel.hits.end(), v.begin(), v.end());
  return sel;
}

template <class T>
void HandPenetration::evaluate(View<T> loss, View<T> d_verts, CView<T> verts, CView<T> obj_rot,
                               CView<T> obj_trans, const PenetrationSelection& sel, T grad_scale) const {
  check_inputs(verts.shape, obj_rot.shape, obj_trans.shape, rows_);
  const int64_t batch = verts.shape[0], frames = verts.shape[1], n = verts.shape[2];
  HOI_CHECK(sel.batch == batch && sel.frames == frames, "hand penetration: the selection is for ", sel.batch,
            " x ", sel.frames, " frames, the inputs have ", batch, " x ", frames);
  check_shape(loss.shape, {batch}, "hand penetration loss");
  if (!d_verts.empty()) check_shape(d_verts.shape, verts.shape, "hand penetration d_verts");
  // n_in of every (sample, frame, direction).
  std::vector<int32_t> inside(static_cast<size_t>(batch * frames * kPenetrationPairs), 0);
  const auto slot = [&](const PenetrationHit& h) {
    return (int64_t(h.sample) * frames + h.frame) * kPenetrationPairs + int(h.pair);
  };
  const Mesh& obj = object_.mesh();
  // A selection of another object or body layout would index outside these meshes.
  const auto check_hit = [&](const PenetrationHit& h) {
    const auto [a, b] = pair_hands(h.pair);
    const int64_t points = a < 0 ? obj.num_vertices() : hands_[a].num_points();
    const int64_t faces = b < 0 ? obj.num_faces() : static_cast<int64_t>(hands_[b].faces.size() / 3);
    HOI_CHECK(h.sample >= 0 && h.sample < batch && h.frame >= 0 && h.frame < frames && h.point >= 0 &&
                  h.point < points && h.face >= 0 && h.face < faces,
              "hand penetration: the selection does not belong to this object and body layout");
  };
  for (const PenetrationHit& hit : sel.hits) {
    check_hit(hit);
    ++inside[slot(hit)];
  }
  std::vector<double> sum(static_cast<size_t>(batch), 0.0);
  for (const PenetrationHit& hit : sel.hits) {
    const int64_t item = int64_t(hit.sample) * frames + hit.frame;
    const T* fv = verts.data + item * n * 3;
    const T* r = obj_rot.data + 9 * item;
    const T* t = obj_trans.data + 3 * item;
    const auto [a_hand, b_hand] = pair_hands(hit.pair);
    // The point v of A and the closest point q of B.
    Vec3d p, q{0, 0, 0};
    if (a_hand < 0) {
      p = geometry::posed_point(r, t, obj.vertex(hit.point));
    } else {
      T v[3];
      hand_point(v, fv, hands_[a_hand], hit.point);
      for (int c = 0; c < 3; ++c) p[c] = double(v[c]);
    }
    if (b_hand < 0) {
      const int32_t* f = obj.face(hit.face);
      double rest[3] = {0, 0, 0};
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) rest[c] += double(hit.bary[k]) * double(obj.vertex(f[k])[c]);
      q = geometry::posed_point(r, t, rest);
    } else {
      const HandRows& hb = hands_[b_hand];
      const int32_t* f = hb.faces.data() + 3 * int64_t(hit.face);
      for (int k = 0; k < 3; ++k) {
        T v[3];
        hand_point(v, fv, hb, f[k]);
        for (int c = 0; c < 3; ++c) q[c] += double(hit.bary[k]) * double(v[c]);
      }
    }
    const double e[3] = {p[0] - q[0], p[1] - q[1], p[2] - q[2]};
    const double d = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2] + 1e-8);
    const double w = 1.0 / double(inside[slot(hit)]) / double(frames);
    sum[hit.sample] += w * d;
    if (d_verts.empty()) continue;
    T* fg = d_verts.data + item * n * 3;
    const double s = w * double(grad_scale) / d;
    const double g[3] = {s * e[0], s * e[1], s * e[2]};  // d(value) / dp; -g to q
    if (a_hand >= 0) add_to_point(fg, hands_[a_hand], hit.point, g);
    if (b_hand < 0) continue;
    const HandRows& hb = hands_[b_hand];
    const int32_t* f = hb.faces.data() + 3 * int64_t(hit.face);
    for (int k = 0; k < 3; ++k) {
      const double gb[3] = {-g[0] * hit.bary[k], -g[1] * hit.bary[k], -g[2] * hit.bary[k]};
      add_to_point(fg, hb, f[k], gb);
    }
  }
  for (int64_t b = 0; b < batch; ++b) loss[b] = T(sum[b]);
}

template <class T>
void HandPenetration::operator()(View<T> loss, View<T> d_verts, CView<T> verts, CView<T> obj_rot,
                                 CView<T> obj_trans, T grad_scale) const {
  evaluate(loss, d_verts, verts, obj_rot, obj_trans, select(verts, obj_rot, obj_trans), grad_scale);
}

#define HOI_INSTANTIATE(T)                                                                      \
  template PenetrationSelection HandPenetration::select<T>(CView<T>, CView<T>, CView<T>) const; \
  template void HandPenetration::evaluate<T>(View<T>, View<T>, CView<T>, CView<T>, CView<T>,    \
                                             const PenetrationSelection&, T) const;             \
  template void HandPenetration::operator()<T>(View<T>, View<T>, CView<T>, CView<T>, CView<T>, T) const;
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::losses
