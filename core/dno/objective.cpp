#include "dno/objective.h"

#include <algorithm>
#include <limits>
#include <numeric>

#include "body/face.h"
#include "body/kinematics.h"
#include "dno/contact_refit.h"
#include "geometry/decimate.h"
#include "geometry/scene.h"
#include "losses/common.h"
#include "losses/contact.h"
#include "losses/motion_losses.h"
#include "losses/release.h"
#include "losses/scene_losses.h"
#include "nn/rng.h"
#include "repr/features.h"
#include "repr/world_motion.h"

namespace hoidini::dno {

namespace {

using body::kAnchors;
using body::kJoints;
constexpr int64_t D = repr::kFeatureDim;

std::vector<float> sample_vertices(const geometry::Mesh& m, uint64_t seed) {
  const int64_t V = m.num_vertices(), n = std::min(V, kObjectLossPoints);
  std::vector<int64_t> ids(V);
  std::iota(ids.begin(), ids.end(), 0);
  nn::Rng rng(seed);
  for (int64_t i = 0; i < n; ++i) std::swap(ids[i], ids[i + rng.uniform_int(V - i)]);  // partial Fisher-Yates
  std::vector<float> out(n * 3);
  for (int64_t i = 0; i < n; ++i) std::copy_n(m.vertex(ids[i]), 3, out.begin() + 3 * i);
  return out;
}

geometry::Mesh object_template(const geometry::Mesh& m) {
  HOI_CHECK(m.num_faces() > 0, "DNO losses: the object mesh has no faces");
  return m.num_faces() > kObjectTemplateFaces ? geometry::decimate(m, kObjectTemplateFaces).mesh : m;
}

// Frames [first, first + n) of every sample of src [B, L, per] -> dst [B, n, per]; with `add`, the
// reverse: dst's frames are added into src's.
template <class T>
void copy_frames(T* dst, const T* src, int64_t B, int64_t L, int64_t first, int64_t n, int64_t per) {
  for (int64_t b = 0; b < B; ++b) std::copy_n(src + (b * L + first) * per, n * per, dst + b * n * per);
}
template <class T>
void add_frames(T* dst, const T* src, int64_t B, int64_t L, int64_t first, int64_t n, int64_t per) {
  for (int64_t b = 0; b < B; ++b) {
    T* d = dst + (b * L + first) * per;
    const T* s = src + b * n * per;
    for (int64_t i = 0; i < n * per; ++i) d[i] += s[i];
  }
}

// The plan's frames [first, first + n) of every sample (its last frame repeated past its end, spec
// 10.1) -> rot [B, n, 9], trans [B, n, 3], contacts [B, n, 60], local points [B, n, 180].
template <class T>
void plan_frames(const ContactPlan& p, int64_t first, int64_t n, T* rot, T* trans, T* contacts, T* local) {
  for (int64_t b = 0; b < p.batch; ++b)
    for (int64_t i = 0; i < n; ++i) {
      const int64_t f = b * p.frames + std::min(first + i, p.frames - 1), o = b * n + i;
      std::copy_n(p.object_rot.data() + f * 9, 9, rot + o * 9);
      std::copy_n(p.object_trans.data() + f * 3, 3, trans + o * 3);
      std::copy_n(p.contacts.data() + f * kAnchors, kAnchors, contacts + o * kAnchors);
      std::copy_n(p.local_points.data() + f * kAnchors * 3, kAnchors * 3, local + o * kAnchors * 3);
    }
}

// The scene's phase-1 object points [N, 3] (rest frame) in T.
template <class T>
View<T> object_points(const LossScene& scene, nn::Arena& a) {
  View<T> rest = a.alloc<T>({static_cast<int64_t>(scene.object_points.size() / 3), 3});
  std::copy(scene.object_points.begin(), scene.object_points.end(), rest.data);
  return rest;
}

// The world motion of normalised features [L, 721] (decode's fields that are not empty).
template <class T>
void decode_normalised(const repr::Motion<T>& out, CView<T> features, CView<T> tfm, const repr::Normalizer& norm,
                       View<T> raw, nn::Arena& scratch) {
  norm.denormalize<T>(raw, features);
  repr::decode<T>(out, CView<T>(raw), tfm, scratch);
}

}  // namespace

const char* term_name(int term) {
  static const char* const names[kTerms] = {
      "object_table", "goal",       "static",  "contact",    "penetration", "body_table", "side_table",
      "jitter",       "foot_skate", "release", "foot_plant", "body_object", "mouth"};
  HOI_CHECK(term >= 0 && term < kTerms, "DNO: no loss term ", term);
  return names[term];
}

std::array<double, kTerms> LossWeights::by_term() const {
  return {object_table, goal,       keep_static, contact,    penetration, body_table, side_table,
          jitter,       foot_skate, release,     foot_plant, body_object, mouth};
}

void release_hands(ContactPlan& plan, int64_t from) {
  const int64_t B = plan.batch, F = plan.frames, A = kAnchors;
  if (plan.release.empty()) plan.release.assign(size_t(B * F), 0);  // a hand-over may have released one
  for (int64_t b = 0; b < B; ++b)
    for (int64_t f = std::max<int64_t>(0, from); f < F; ++f) {
      plan.release[size_t(b * F + f)] = losses::kReleaseBoth;
      std::fill_n(plan.contacts.begin() + (b * F + f) * A, A, 0.0f);
    }
}

std::vector<float> reachable_vertices(const geometry::Mesh& mesh) {
  using geometry::operator*, geometry::operator+;  // Vec3d is a std::array: no argument-dependent lookup
  const geometry::Scene scene(mesh);
  const std::vector<float> normals = geometry::vertex_normals(mesh);
  std::vector<float> out;
  const auto escapes = [&](const geometry::Vec3f& p, geometry::Vec3d d) {
    const double n = geometry::norm(d);
    return !scene.first_hit(p, {float(d[0] / n), float(d[1] / n), float(d[2] / n)}).hit;
  };
  for (int64_t v = 0; v < mesh.num_vertices(); ++v) {
    const float* x = mesh.vertex(v);
    const geometry::Vec3d n{normals[3 * v], normals[3 * v + 1], normals[3 * v + 2]};
    if (geometry::norm(n) < 1e-6) continue;  // faces that cancel: no outward side to reach from
    // Start just off the surface so that the vertex's own faces do not count.
    const geometry::Vec3f p{float(x[0] + 1e-4 * n[0]), float(x[1] + 1e-4 * n[1]), float(x[2] + 1e-4 * n[2])};
    if (!escapes(p, n)) continue;
    // Two directions perpendicular to n.
    const geometry::Vec3d a = std::abs(n[0]) < 0.9 ? geometry::Vec3d{1, 0, 0} : geometry::Vec3d{0, 1, 0};
    const geometry::Vec3d u = geometry::normalized(geometry::cross(n, a)), w = geometry::cross(n, u);
    int free = 0;
    for (const geometry::Vec3d& t : {u, -1.0 * u, w, -1.0 * w}) free += escapes(p, n + t);
    if (free >= 3) out.insert(out.end(), x, x + 3);
  }
  if (out.empty()) out = mesh.vertices;
  return out;
}

LossScene::LossScene(const body::BodyModel& b, const geometry::Mesh& object, const geometry::Table& t,
                     uint64_t seed, double frames_per_second)
    : body(b),
      layout(losses::body_loss_vertices(b)),
      skin(b, layout.ids),
      table(t),
      object_points(sample_vertices(object, seed)),
      object_template(dno::object_template(object)),
      contact_vertices(reachable_vertices(object_template)),
      penetration(layout, object_template),
      capsules(losses::body_capsules(b)),
      mouth(body::find_rest_mouth_point(b)),
      fps(frames_per_second) {}

ContactPlan plan_from_features(CView<float> features, CView<float> decode_tfm, const repr::Normalizer& normalizer) {
  HOI_CHECK(features.shape.rank == 3 && features.shape[2] == D, "contact plan: features must be [B, F, 721], got ",
            features.shape.str());
  const int64_t B = features.shape[0], F = features.shape[1];
  nn::check_shape(decode_tfm.shape, nn::Shape{B, 4, 4}, "contact plan decode transforms");
  ContactPlan p;
  p.batch = B, p.frames = F;
  p.object_rot.resize(B * F * 9);
  p.object_trans.resize(B * F * 3);
  p.contacts.resize(B * F * kAnchors);
  p.local_points.resize(B * F * kAnchors * 3);
  nn::Arena scratch(size_t{1} << 20);
  std::vector<float> raw(F * D);
  for (int64_t b = 0; b < B; ++b) {
    const repr::Motion<float> m{{}, {}, {}, {p.object_rot.data() + b * F * 9, {F, 3, 3}},
                                {p.object_trans.data() + b * F * 3, {F, 3}},
                                {p.contacts.data() + b * F * kAnchors, {F, kAnchors}},
                                {p.local_points.data() + b * F * kAnchors * 3, {F, kAnchors, 3}}};
    decode_normalised<float>(m, CView<float>(features.data + b * F * D, {F, D}),
                             CView<float>(decode_tfm.data + b * 16, {4, 4}), normalizer, View<float>(raw.data(), {F, D}),
                             scratch);
  }
  return p;
}

void nearest_neighbour_contacts(ContactPlan& plan, CView<float> features, CView<float> decode_tfm,
                                const repr::Normalizer& normalizer, const LossScene& scene) {
  const int64_t B = plan.batch, F = plan.frames;
  nn::check_shape(features.shape, nn::Shape{B, F, D}, "nearest-neighbour contacts features");
  const body::BodyModel& body = scene.body;
  const body::SkinSet anchors(body, std::vector<int32_t>(body.anchors.begin(), body.anchors.end()));
  const CView<float> tmpl = scene.contact_view();
  for (int64_t b = 0; b < B; ++b) {
    const std::vector<float> verts =
        repr::world_motion(CView<float>(features.data + b * F * D, {F, D}), CView<float>(decode_tfm.data + b * 16, {4, 4}),
                           normalizer, body, &anchors)
            .vertices;
    for (int64_t f = 0; f < F; ++f) {
      const float* r = plan.object_rot.data() + (b * F + f) * 9;
      const float* t = plan.object_trans.data() + (b * F + f) * 3;
      for (int a = 0; a < kAnchors; ++a) {
        const float* x = verts.data() + (f * kAnchors + a) * 3;
        std::copy_n(tmpl.data + 3 * losses::nearest_rest_vertex(x, r, t, tmpl), 3,
                    plan.local_points.begin() + ((b * F + f) * kAnchors + a) * 3);
      }
    }
  }
}

template <class T>
SegmentObjective<T>::SegmentObjective(const LossScene& scene, const repr::Normalizer& normalizer,
                                      CView<float> decode_tfm, Objective objective,
                                      const LossWeights& weights, const std::vector<losses::GoalPose>& goals,
                                      ContactPlan* plan, int64_t refit_every, RefitTargets refit)
    : scene_(scene),
      normalizer_(normalizer),
      decode_tfm_(decode_tfm),
      objective_(objective),
      weights_(weights.by_term()),
      goals_(goals),
      plan_(plan),
      refit_every_(refit_every),
      refit_targets_(refit),
      scratch_(size_t{8} << 20) {
  HOI_CHECK(objective != Objective::Human || plan, "DNO: the human-centric objective needs a contact plan");
  HOI_CHECK(refit_every >= 0, "DNO: the contact refit interval must be >= 0, got ", refit_every);
  HOI_CHECK(refit_every == 0 || objective == Objective::Human,
            "DNO: only the human-centric objective refits contacts");
}

template <class T>
void SegmentObjective<T>::refit_plan(CView<T> verts, CView<T> contacts, CView<T> rot, CView<T> trans,
                                     int64_t start, int64_t n) {
  const int64_t B = plan_->batch, A = kAnchors, rows = std::min(n, plan_->frames - start);
  if (rows <= 0) return;
  const int64_t m = verts.shape[2];
  const View<T> anchors = scratch_.alloc<T>({n, A, 3});  // within the calling operator()'s scope
  for (int64_t b = 0; b < B; ++b) {
    for (int64_t i = 0; i < n; ++i)
      for (int a = 0; a < A; ++a)
        std::copy_n(verts.data + ((b * n + i) * m + scene_.layout.anchors[a]) * 3, 3,
                    anchors.data + (i * A + a) * 3);
    const int64_t seg = b * n;  // the segment's rows of sample b
    // NearestToHand passes no targets: each anchor gets its own nearest point.
    refit_contact_points<T>(
        View<float>(plan_->local_points.data() + (b * plan_->frames + start) * A * 3, {rows, A, 3}),
        CView<T>(anchors.data, {rows, A, 3}),
        refit_targets_ == RefitTargets::NearestToHand
            ? CView<T>()
            : CView<T>(snapped_targets_.data() + seg * A * 3, {rows, A, 3}),
        CView<T>(contacts.data + seg * A, {rows, A}), CView<T>(rot.data + seg * 9, {rows, 3, 3}),
        CView<T>(trans.data + seg * 3, {rows, 3}), scene_.contact_view());
  }
}

// What one call of the objective works on: the decoded buffer [B, L, ...] of history + x (raw keeps
// the de-normalised buffers for the backward), the gradients of its fields, and where the terms go.
template <class T>
struct SegmentObjective<T>::Call {
  int64_t B = 0, P = 0, S = 0, L = 0;
  View<T> raw, lrot, trans, orot, otrans, contacts, local;
  View<T> d_lrot, d_trans, d_orot, d_otrans;
  View<T> value;  // [B] the current term's values
  std::vector<double>* losses = nullptr;
  std::vector<double>* terms = nullptr;
  const std::array<double, kTerms>* weights = nullptr;
  // Adds the term's value to the terms and, weighted (times `scale`), to the losses.
  void record(int term, double scale = 1) {
    for (int64_t b = 0; b < B; ++b) {
      (*terms)[b * kTerms + term] += double(value[b]);
      (*losses)[b] += scale * (*weights)[term] * double(value[b]);
    }
  }
  T w(int term) const { return T((*weights)[term]); }
};

template <class T>
void SegmentObjective<T>::operator()(CView<T> x, const diffusion::SegmentInput<T>& in, std::vector<double>& losses_out,
                                     std::vector<double>& terms, View<T> d_x) {
  HOI_CHECK(x.shape.rank == 3 && x.shape[2] == D, "DNO objective: x must be [B, P, 721], got ", x.shape.str());
  const int64_t B = x.shape[0], S = in.start, cap = in.history.shape[1];
  HOI_CHECK(S >= 1 && in.history.shape[0] == B && cap >= S, "DNO objective: history ", in.history.shape.str(),
            " does not hold ", S, " frames of ", B, " samples");
  nn::check_shape(d_x.shape, x.shape, "DNO objective gradient");
  nn::check_shape(decode_tfm_.shape, nn::Shape{B, 4, 4}, "DNO objective decode transforms");
  if (plan_ && objective_ == Objective::Human)
    HOI_CHECK(plan_->batch == B, "DNO objective: the contact plan has ", plan_->batch, " samples, not ", B);
  nn::ArenaScope scope(scratch_);
  Call c;
  decode(c, x, in);
  c.value = scratch_.alloc<T>({B});
  losses_out.assign(B, 0.0);
  terms.assign(B * kTerms, 0.0);
  c.losses = &losses_out, c.terms = &terms, c.weights = &weights_;
  if (objective_ != Objective::Human) object_terms(c);
  if (objective_ != Objective::Object) human_terms(c);
  decode_backward(c, d_x);
}

template <class T>
void SegmentObjective<T>::decode(Call& c, CView<T> x, const diffusion::SegmentInput<T>& in) {
  nn::Arena& a = scratch_;
  const int64_t B = x.shape[0], P = x.shape[1], S = in.start, L = S + P, cap = in.history.shape[1];
  const int64_t J = kJoints, A = kAnchors;
  c.B = B, c.P = P, c.S = S, c.L = L;
  View<T> full = a.alloc<T>({L, D});
  c.raw = a.alloc<T>({B, L, D});
  c.lrot = a.alloc<T>({B, L, J, 9}), c.trans = a.alloc<T>({B, L, 3}), c.orot = a.alloc<T>({B, L, 3, 3}),
  c.otrans = a.alloc<T>({B, L, 3}), c.contacts = a.alloc<T>({B, L, A}), c.local = a.alloc<T>({B, L, A, 3});
  std::vector<T> tfm(16);
  for (int64_t b = 0; b < B; ++b) {
    std::copy_n(in.history.data + b * cap * D, S * D, full.data);
    std::copy_n(x.data + b * P * D, P * D, full.data + S * D);
    for (int i = 0; i < 16; ++i) tfm[i] = T(decode_tfm_.data[b * 16 + i]);
    const repr::Motion<T> m{{c.lrot.data + b * L * J * 9, {L, J, 3, 3}}, {c.trans.data + b * L * 3, {L, 3}}, {},
                            {c.orot.data + b * L * 9, {L, 3, 3}},          {c.otrans.data + b * L * 3, {L, 3}},
                            {c.contacts.data + b * L * A, {L, A}},         {c.local.data + b * L * A * 3, {L, A, 3}}};
    decode_normalised<T>(m, CView<T>(full), CView<T>(tfm.data(), {4, 4}), normalizer_,
                         View<T>(c.raw.data + b * L * D, {L, D}), a);
  }
  c.d_lrot = a.zeros<T>(c.lrot.shape), c.d_trans = a.zeros<T>(c.trans.shape), c.d_orot = a.zeros<T>(c.orot.shape),
  c.d_otrans = a.zeros<T>(c.otrans.shape);
}

template <class T>
void SegmentObjective<T>::object_terms(Call& c) {
  nn::Arena& a = scratch_;
  const int64_t B = c.B, P = c.P, S = c.S, L = c.L;
  // The object's points over the segment's frames.
  const CView<T> rest = object_points<T>(scene_, a);
  const int64_t N = rest.shape[0];
  View<T> r_seg = a.alloc<T>({B, P, 3, 3}), t_seg = a.alloc<T>({B, P, 3}), pts = a.alloc<T>({B, P, N, 3});
  copy_frames(r_seg.data, c.orot.data, B, L, S, P, 9);
  copy_frames(t_seg.data, c.otrans.data, B, L, S, P, 3);
  losses::pose_points<T>(pts, r_seg, t_seg, rest);
  View<T> d_pts = a.zeros<T>(pts.shape), d_r = a.zeros<T>(r_seg.shape), d_t = a.zeros<T>(t_seg.shape);
  losses::object_above_table<T>(c.value, d_pts, pts, scene_.table, 0, c.w(kObjectTable));
  c.record(kObjectTable);
  object_body_phase1(c, pts, d_pts);
  losses::pose_points_backward<T>(d_r, d_t, d_pts, rest);
  add_frames(c.d_orot.data, d_r.data, B, L, S, P, 9);
  add_frames(c.d_otrans.data, d_t.data, B, L, S, P, 3);
  for (const losses::GoalPose& g : goals_) {
    losses::goal_loss<T>(c.value, c.d_orot, c.d_otrans, c.orot, c.otrans, g, S, T(g.weight * weights_[kGoal]));
    c.record(kGoal, g.weight);
  }
  losses::object_static<T>(c.value, c.d_orot, c.d_otrans, c.orot, c.otrans, c.contacts, c.w(kStatic));
  c.record(kStatic);
}

template <class T>
void SegmentObjective<T>::contact_targets(Call& c, CView<T> verts, View<T> tr, View<T> tt, View<T> tc, View<T> tl,
                                          View<T> targets) {
  const int64_t B = c.B, P = c.P, S = c.S, L = c.L, A = kAnchors;
  if (objective_ != Objective::Human) {
    copy_frames(tr.data, c.orot.data, B, L, S, P, 9);
    copy_frames(tt.data, c.otrans.data, B, L, S, P, 3);
    copy_frames(tc.data, c.contacts.data, B, L, S, P, A);
    copy_frames(tl.data, c.local.data, B, L, S, P, A * 3);
    losses::contact_targets<T>(targets, tl, tr, tt, scene_.contact_view());
    return;
  }
  plan_frames(*plan_, S, P, tr.data, tt.data, tc.data, tl.data);
  // The plan is fixed between refits: snap its points once, not at every step.
  if (cached_start_ != S || static_cast<int64_t>(cached_targets_.size()) != targets.numel()) {
    losses::contact_targets<T>(targets, tl, tr, tt, scene_.contact_view());
    cached_targets_.assign(targets.begin(), targets.end());
    snapped_targets_ = cached_targets_;
    cached_start_ = S;
    calls_ = 0;
  }
  if (refit_every_ > 0 && calls_ > 0 && calls_ % refit_every_ == 0) {
    refit_plan(verts, tc, tr, tt, S, P);
    plan_frames(*plan_, S, P, tr.data, tt.data, tc.data, tl.data);
    losses::contact_targets<T>(targets, tl, tr, tt, scene_.contact_view());
    cached_targets_.assign(targets.begin(), targets.end());
    ++refits_;
  }
  ++calls_;
  std::copy(cached_targets_.begin(), cached_targets_.end(), targets.data);
}

// The release term over the segment's frames that the plan releases (none: 0).
template <class T>
void SegmentObjective<T>::release_term(Call& c, CView<T> v4, CView<T> rot, CView<T> trans, View<T> d_verts) {
  const int64_t B = c.B, P = c.P, S = c.S;
  std::vector<uint8_t> mask(size_t(B * P), 0);
  bool any = false;
  // The plan covers the output frames; a segment may run past them (a window longer than the job).
  const int64_t rows = plan_ ? std::clamp<int64_t>(plan_->frames - S, 0, P) : 0;
  if (plan_ && !plan_->release.empty())
    for (int64_t b = 0; b < B; ++b)
      for (int64_t p = 0; p < rows; ++p) {
        mask[size_t(b * P + p)] = plan_->release[size_t(b * plan_->frames + S + p)];
        any = any || mask[size_t(b * P + p)];
      }
  const std::vector<losses::ReleasePoint> points =
      any ? losses::release_select<T>(v4, scene_.layout, rot, trans, scene_.penetration.object(), mask,
                                      losses::kReleaseClearance)
          : std::vector<losses::ReleasePoint>();
  losses::release_loss<T>(c.value, d_verts, v4, scene_.layout, points, mask, losses::kReleaseClearance, c.w(kRelease));
  c.record(kRelease);
}

// The object out of the body (but for arms and hands) over the segment's frames: the body's bones (joints and
// global rotations [B * P, 52, ...]) against the object's points [B, P, N, 3]; d_points may be empty
// (the object is the plan's, a constant).
template <class T>
void SegmentObjective<T>::object_body_term(Call& c, CView<T> joints, CView<T> grot, CView<T> points,
                                           View<T> d_joints, View<T> d_grot, View<T> d_points) {
  const int64_t B = c.B, P = c.P, J = kJoints;
  const CView<float> rest_joints(scene_.body.rest_joints.data(), {J, 3});
  const auto shaped = [](View<T> v, nn::Shape s) { return v.empty() ? View<T>() : v.reshape(s); };
  losses::object_in_body<T>(c.value, shaped(d_joints, {B, P, J, 3}), shaped(d_grot, {B, P, J, 9}), d_points,
                            joints.reshape({B, P, J, 3}), grot.reshape({B, P, J, 9}), rest_joints, points,
                            scene_.capsules, c.w(kBodyObject));
  c.record(kBodyObject);
}

// The mouth at the rim over the segment's sip frames (phase 2; phase 3 records it; none: 0). Its
// gradient reaches only the local rotations of the spine, neck and head (losses::kMouthBendJoints):
// the head comes to the cup by bending, not by moving the root.
template <class T>
void SegmentObjective<T>::mouth_term(Call& c, const Posed& w, CView<T> joints, CView<T> grot, CView<T> rot,
                                     CView<T> trans) {
  nn::Arena& a = scratch_;
  const int64_t B = c.B, P = c.P, S = c.S, L = c.L, W = P + 1, J = kJoints;
  const CView<float> rest_joints(scene_.body.rest_joints.data(), {J, 3});
  std::vector<uint8_t> on(size_t(P), 0);
  const MouthGoal m = plan_ ? plan_->mouth : MouthGoal{};
  if (m.active() && scene_.mouth)
    for (int64_t p = 0; p < P; ++p) on[size_t(p)] = S + p >= m.first && S + p <= m.last;
  const bool sips = std::find(on.begin(), on.end(), uint8_t(1)) != on.end();
  // The gradient buffers only where there is a sip (the term is 0 and gradient-free elsewhere).
  View<T> dj_s = sips ? a.zeros<T>({B, P, J, 3}) : View<T>(),
          dg_s = sips ? a.zeros<T>({B, P, J, 9}) : View<T>();
  losses::mouth_to_rim<T>(c.value, dj_s, dg_s, joints.reshape({B, P, J, 3}), grot.reshape({B, P, J, 9}),
                          rest_joints, scene_.mouth.value_or(std::array<double, 3>{}), rot, trans, m.place,
                          on, losses::kMouthSlack, c.w(kMouth));
  c.record(kMouth);
  if (!sips) return;
  View<T> d_joints = a.zeros<T>({B, W, J, 3}), d_grot = a.zeros<T>({B, W, J, 9});
  add_frames(d_joints.data, dj_s.data, B, W, 1, P, J * 3);
  add_frames(d_grot.data, dg_s.data, B, W, 1, P, J * 9);
  View<T> d_lrot = a.zeros<T>(w.lrot.shape);
  losses::mouth_bend_backward<T>(d_lrot, d_joints.reshape({B * W, J, 3}), d_grot.reshape({B * W, J, 9}),
                                 w.lrot, w.grot, rest_joints);
  add_frames(c.d_lrot.data, d_lrot.data, B, L, S - 1, W, J * 9);
}

// Phase 1's object-in-body term: FK of the segment's frames (the sample's own body), the gradient to
// the object's points only (d_points, added): phase 1 moves the object out of the body, not the body
// off the object (docs/decisions.md "The object out of the legs and torso").
template <class T>
void SegmentObjective<T>::object_body_phase1(Call& c, CView<T> points, View<T> d_points) {
  const Posed s = pose_frames(c, c.S, c.P);
  object_body_term(c, s.joints, s.grot, points, {}, {}, d_points);
}

template <class T>
typename SegmentObjective<T>::Posed SegmentObjective<T>::pose_frames(Call& c, int64_t first, int64_t count) {
  nn::Arena& a = scratch_;
  const int64_t B = c.B, L = c.L, J = kJoints;
  Posed p{a.alloc<T>({B * count, J, 3, 3}), a.alloc<T>({B * count, 3}), a.alloc<T>({B * count, J, 3, 3}),
          a.alloc<T>({B * count, J, 3})};
  copy_frames(p.lrot.data, c.lrot.data, B, L, first, count, J * 9);
  copy_frames(p.trans.data, c.trans.data, B, L, first, count, 3);
  body::forward_kinematics<T>(p.grot, p.joints, p.lrot, p.trans,
                              CView<float>(scene_.body.rest_joints.data(), {J, 3}));
  return p;
}

template <class T>
void SegmentObjective<T>::human_terms(Call& c) {
  nn::Arena& a = scratch_;
  const int64_t B = c.B, P = c.P, S = c.S, L = c.L, J = kJoints, A = kAnchors;
  // FK over the segment plus its previous frame; the vertex terms on the segment's frames.
  const int64_t W = P + 1, n = scene_.skin.size();
  const CView<float> rest_joints(scene_.body.rest_joints.data(), {J, 3});
  const auto [lrot_w, trans_w, grot_w, joints_w] = pose_frames(c, S - 1, W);
  View<T> grot_s = a.alloc<T>({B * P, J, 3, 3}), joints_s = a.alloc<T>({B * P, J, 3});
  copy_frames(grot_s.data, grot_w.data, B, W, 1, P, J * 9);
  copy_frames(joints_s.data, joints_w.data, B, W, 1, P, J * 3);
  View<T> lrot_s;
  if (scene_.body.has_pose_dirs()) {
    lrot_s = a.alloc<T>({B * P, J, 3, 3});
    copy_frames(lrot_s.data, lrot_w.data, B, W, 1, P, J * 9);
  }
  View<T> verts = a.alloc<T>({B * P, n, 3});
  body::skin_forward<T>(verts, {}, scene_.skin, grot_s, joints_s, lrot_s, a);
  const View<T> v4 = verts.reshape({B, P, n, 3});

  // The targets: the plan's (phase 2) or the sample's own, constants either way.
  View<T> tr = a.alloc<T>({B, P, 3, 3}), tt = a.alloc<T>({B, P, 3}), tc = a.alloc<T>({B, P, A}),
          tl = a.alloc<T>({B, P, A, 3}), targets = a.alloc<T>({B, P, A, 3});
  contact_targets(c, v4, tr, tt, tc, tl, targets);

  View<T> d_verts = a.zeros<T>(v4.shape), d_joints_w = a.zeros<T>(joints_w.shape);
  const View<T> dj4 = d_joints_w.reshape({B, W, J, 3});
  const CView<T> j4 = CView<T>(joints_w).reshape({B, W, J, 3});
  losses::contact_loss<T>(c.value, d_verts, v4, scene_.layout, targets, tc, c.w(kContact));
  c.record(kContact);
  scene_.penetration(c.value, d_verts, CView<T>(v4), CView<T>(tr), CView<T>(tt), c.w(kPenetration));
  c.record(kPenetration);
  losses::body_above_table<T>(c.value, d_verts, v4, scene_.layout, scene_.table, c.w(kBodyTable));
  c.record(kBodyTable);
  losses::torso_side_table<T>(c.value, d_verts, v4, scene_.layout, scene_.table, c.w(kSideTable));
  c.record(kSideTable);
  losses::joint_jitter<T>(c.value, dj4, j4, scene_.fps, c.w(kJitter));
  c.record(kJitter);
  losses::foot_skate<T>(c.value, dj4, j4, c.w(kFootSkate));
  c.record(kFootSkate);
  losses::foot_plant<T>(c.value, dj4, j4, c.w(kFootPlant));
  c.record(kFootPlant);
  release_term(c, v4, tr, tt, d_verts);

  // Back through skinning and FK to the window's rotations and translations; the object term reads
  // the bones directly and adds to the same gradients.
  View<T> d_grot_s = a.alloc<T>(grot_s.shape), d_joints_s = a.alloc<T>(joints_s.shape), d_lrot_s;
  if (!lrot_s.empty()) d_lrot_s = a.alloc<T>(lrot_s.shape);
  body::skin_backward<T>(d_grot_s, d_joints_s, d_lrot_s, d_verts.reshape({B * P, n, 3}), scene_.skin, grot_s, lrot_s,
                         {}, a);
  if (objective_ == Objective::Human) {  // Both: object_terms has it, on the sample's own object
    const CView<T> rest = object_points<T>(scene_, a);
    View<T> pts = a.alloc<T>({B, P, rest.shape[0], 3});
    losses::pose_points<T>(pts, tr, tt, rest);
    object_body_term(c, joints_s, grot_s, pts, d_joints_s, d_grot_s, {});
  }
  View<T> d_grot_w = a.zeros<T>(grot_w.shape), d_lrot_w = a.zeros<T>(lrot_w.shape),
          d_trans_w = a.alloc<T>(trans_w.shape);
  add_frames(d_grot_w.data, d_grot_s.data, B, W, 1, P, J * 9);
  add_frames(d_joints_w.data, d_joints_s.data, B, W, 1, P, J * 3);
  if (!d_lrot_s.empty()) add_frames(d_lrot_w.data, d_lrot_s.data, B, W, 1, P, J * 9);
  body::forward_kinematics_backward<T>(d_lrot_w, d_trans_w, d_grot_w, d_joints_w, lrot_w, grot_w, rest_joints,
                                       /*accumulate=*/true);
  add_frames(c.d_lrot.data, d_lrot_w.data, B, L, S - 1, W, J * 9);
  add_frames(c.d_trans.data, d_trans_w.data, B, L, S - 1, W, 3);
  mouth_term(c, {lrot_w, trans_w, grot_w, joints_w}, joints_s, grot_s, tr, tt);
}

template <class T>
void SegmentObjective<T>::decode_backward(Call& c, View<T> d_x) {
  nn::Arena& a = scratch_;
  const int64_t B = c.B, P = c.P, S = c.S, L = c.L, J = kJoints;
  // Back through decoding and de-normalisation; only the segment's own rows are variables.
  View<T> d_full = a.alloc<T>({L, D});
  std::vector<T> tfm(16);
  for (int64_t b = 0; b < B; ++b) {
    for (int i = 0; i < 16; ++i) tfm[i] = T(decode_tfm_.data[b * 16 + i]);
    const repr::Motion<const T> dg{{c.d_lrot.data + b * L * J * 9, {L, J, 3, 3}},
                                   {c.d_trans.data + b * L * 3, {L, 3}},
                                   {},
                                   {c.d_orot.data + b * L * 9, {L, 3, 3}},
                                   {c.d_otrans.data + b * L * 3, {L, 3}},
                                   {},
                                   {}};
    repr::decode_backward<T>(d_full, dg, CView<T>(c.raw.data + b * L * D, {L, D}), CView<T>(tfm.data(), {4, 4}), a);
    normalizer_.denormalize_backward<T>(View<T>(d_x.data + b * P * D, {P, D}), CView<T>(d_full.data + S * D, {P, D}));
  }
}

template class SegmentObjective<float>;
template class SegmentObjective<double>;

}  // namespace hoidini::dno
