#include "body/skinning.h"

#include <algorithm>
#include <array>
#include <numeric>
#include <type_traits>

#include "body/mat3.h"
#include "body/skeleton.h"
#include "nn/gemm.h"

namespace hoidini::body {

namespace {

constexpr int64_t kPoseFeatures = (kJoints - 1) * 9;  // (L_j - I) of the 51 non-root joints
constexpr int64_t kBlock = 128;  // vertices per GEMM block of the pose blend shapes and per task
constexpr int64_t kGroups = 8;   // fixed partial sums of the pose-dirs gradient: thread-count independent

int64_t blocks(int64_t n) {
  return (n + kBlock - 1) / kBlock;
}

}  // namespace

SkinSet::SkinSet(const BodyModel& model, std::vector<int32_t> vertex_ids) : model_(&model) {
  const int64_t nv = model.num_vertices();
  HOI_CHECK(model.skin_offsets.size() == static_cast<size_t>(nv + 1), model.name,
            ": skinning tables do not fit the vertices");
  if (vertex_ids.empty()) {
    vertex_ids.resize(static_cast<size_t>(nv));
    std::iota(vertex_ids.begin(), vertex_ids.end(), 0);
  }
  ids_ = std::move(vertex_ids);
  bool ascending_range = true;
  for (size_t k = 0; k < ids_.size(); ++k) {
    HOI_CHECK(ids_[k] >= 0 && ids_[k] < nv, model.name, ": skinned vertex id ", ids_[k], " out of range");
    ascending_range = ascending_range && ids_[k] == ids_[0] + static_cast<int32_t>(k);
  }
  if (!model.has_pose_dirs()) return;
  if (ascending_range) {
    first_ = ids_.empty() ? 0 : ids_[0];
  } else {
    gathered_dirs_.resize(ids_.size() * 3 * kPoseFeatures);
    for (size_t k = 0; k < ids_.size(); ++k)
      std::copy_n(model.pose_dirs.data() + ids_[k] * 3 * kPoseFeatures, 3 * kPoseFeatures,
                  gathered_dirs_.data() + k * 3 * kPoseFeatures);
  }
}

const float* SkinSet::pose_dirs() const {
  if (!model_->has_pose_dirs()) return nullptr;
  return gathered_dirs_.empty() ? model_->pose_dirs.data() + first_ * 3 * kPoseFeatures
                                : gathered_dirs_.data();
}

namespace {

struct Dims {
  int64_t nf, n;
};

Dims check_inputs(const SkinSet& set, const nn::Shape& global_rot, const nn::Shape& local_rot, bool blend,
                  const char* what) {
  HOI_CHECK(global_rot.numel() % (kJoints * 9) == 0, what, ": global rotations ", global_rot.str(),
            ", expected [F, 52, 3, 3]");
  const int64_t nf = global_rot.numel() / (kJoints * 9);
  if (blend) {
    HOI_CHECK(set.model().has_pose_dirs(), what, ": ", set.model().name, " has no pose blend shapes");
    HOI_CHECK(local_rot.numel() == nf * kJoints * 9, what, ": local rotations ", local_rot.str(),
              " vs global ", global_rot.str());
  }
  return {nf, set.size()};
}

void check_count(int64_t got, int64_t want, const nn::Shape& s, const char* what, const char* name) {
  HOI_CHECK(got == want, what, ": ", name, " ", s.str(), " holds ", got, " values, expected ", want);
}

// The set's pose_dirs rows as T: the model's floats, or a converted copy for double (tests only).
template <class T>
const T* dirs_as(const SkinSet& set, nn::Arena& scratch) {
  if constexpr (std::is_same_v<T, float>) {
    return set.pose_dirs();
  } else {
    View<T> d = scratch.alloc<T>({set.size() * 3, kPoseFeatures});
    std::copy_n(set.pose_dirs(), d.numel(), d.data);
    return d.data;
  }
}

// v_posed [F, n, 3] = v_rest + pose_dirs . (L_j - I).
template <class T>
void pose_blend_forward(View<T> v_posed, const SkinSet& set, CView<T> local_rot, Dims d, nn::Arena& scratch) {
  const T* dirs = dirs_as<T>(set, scratch);
  View<T> feat = scratch.alloc<T>({d.nf, kPoseFeatures});
  for (int64_t f = 0; f < d.nf; ++f)
    for (int64_t i = 0; i < kPoseFeatures; ++i) {
      const int64_t e = i % 9;
      feat.data[f * kPoseFeatures + i] =
          local_rot.data[f * kJoints * 9 + 9 + i] - ((e == 0 || e == 4 || e == 8) ? T(1) : T(0));
    }
  const float* rest = set.model().rest_vertices.data();
  const int32_t* ids = set.vertex_ids().data();
  const int64_t nb = blocks(d.n), ld = d.n * 3;
#pragma omp parallel for schedule(dynamic)
  for (int64_t b = 0; b < nb; ++b) {
    const int64_t k0 = b * kBlock, cnt = std::min(kBlock, d.n - k0);
    nn::gemm<T>(nn::Op::N, nn::Op::T, T(1), nn::cmat(feat),
                {dirs + k0 * 3 * kPoseFeatures, cnt * 3, kPoseFeatures, kPoseFeatures}, T(0),
                {v_posed.data + k0 * 3, d.nf, cnt * 3, ld});
    for (int64_t f = 0; f < d.nf; ++f)
      for (int64_t k = k0; k < k0 + cnt; ++k)
        for (int c = 0; c < 3; ++c) v_posed.data[f * ld + k * 3 + c] += T(rest[ids[k] * 3 + c]);
  }
}

}  // namespace

template <class T>
void skin_forward(View<T> verts, View<T> v_posed, const SkinSet& set, CView<T> global_rot, CView<T> joints,
                  CView<T> local_rot, nn::Arena& scratch) {
  const bool blend = !local_rot.empty();
  const Dims d = check_inputs(set, global_rot.shape, local_rot.shape, blend, "skin_forward");
  check_count(joints.numel(), d.nf * kJoints * 3, joints.shape, "skin_forward", "joints");
  check_count(verts.numel(), d.nf * d.n * 3, verts.shape, "skin_forward", "vertices");
  HOI_CHECK(blend || v_posed.empty(), "skin_forward: v_posed is only kept with pose blend shapes");
  if (!v_posed.empty())
    check_count(v_posed.numel(), d.nf * d.n * 3, v_posed.shape, "skin_forward", "v_posed");
  nn::ArenaScope scope(scratch);
  const BodyModel& m = set.model();
  const T* posed = nullptr;
  if (blend) {
    View<T> vp = v_posed.empty() ? scratch.alloc<T>({d.nf, d.n, 3}) : v_posed;
    pose_blend_forward(vp, set, local_rot, d, scratch);
    posed = vp.data;
  }
  // Rows of each joint's affine map [G_j | p_j - G_j J_j], 12 values, so a vertex blends one 3x4.
  View<T> aff = scratch.alloc<T>({d.nf, kJoints, 12});
#pragma omp parallel for schedule(static) if (d.nf >= 8)
  for (int64_t f = 0; f < d.nf; ++f)
    for (int j = 0; j < kJoints; ++j) {
      const T* g = global_rot.data + (f * kJoints + j) * 9;
      const T* p = joints.data + (f * kJoints + j) * 3;
      const T rj[3] = {T(m.rest_joints[j * 3]), T(m.rest_joints[j * 3 + 1]), T(m.rest_joints[j * 3 + 2])};
      T* a = aff.data + (f * kJoints + j) * 12;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) a[r * 4 + c] = g[r * 3 + c];
        a[r * 4 + 3] = p[r] - (g[r * 3] * rj[0] + g[r * 3 + 1] * rj[1] + g[r * 3 + 2] * rj[2]);
      }
    }
  const float* rest = m.rest_vertices.data();
  const int32_t* ids = set.vertex_ids().data();
  const int32_t* offs = m.skin_offsets.data();
  const int32_t* sj = m.skin_joints.data();
  const float* sw = m.skin_weights.data();
  const int64_t nb = blocks(d.n);
#pragma omp parallel for collapse(2) schedule(static)
  for (int64_t f = 0; f < d.nf; ++f)
    for (int64_t b = 0; b < nb; ++b) {
      const T* af = aff.data + f * kJoints * 12;
      for (int64_t k = b * kBlock; k < std::min(d.n, (b + 1) * kBlock); ++k) {
        const int32_t v = ids[k];
        T blended[12] = {};
        for (int32_t e = offs[v]; e < offs[v + 1]; ++e) {
          const T w = T(sw[e]);
          const T* a = af + sj[e] * 12;
          for (int i = 0; i < 12; ++i) blended[i] += w * a[i];
        }
        T x[3];
        for (int c = 0; c < 3; ++c) x[c] = posed ? posed[(f * d.n + k) * 3 + c] : T(rest[v * 3 + c]);
        T* out = verts.data + (f * d.n + k) * 3;
        for (int r = 0; r < 3; ++r)
          out[r] = blended[r * 4] * x[0] + blended[r * 4 + 1] * x[1] + blended[r * 4 + 2] * x[2] +
                   blended[r * 4 + 3];
      }
    }
}

template <class T>
void skin_backward(View<T> d_global_rot, View<T> d_joints, View<T> d_local_rot, CView<T> d_verts,
                   const SkinSet& set, CView<T> global_rot, CView<T> local_rot, CView<T> v_posed,
                   nn::Arena& scratch) {
  const bool blend = !local_rot.empty();
  const Dims d = check_inputs(set, global_rot.shape, local_rot.shape, blend, "skin_backward");
  check_count(d_verts.numel(), d.nf * d.n * 3, d_verts.shape, "skin_backward", "vertex gradient");
  if (!d_global_rot.empty())
    check_count(d_global_rot.numel(), d.nf * kJoints * 9, d_global_rot.shape, "skin_backward",
                "global rotation gradient");
  if (!d_joints.empty())
    check_count(d_joints.numel(), d.nf * kJoints * 3, d_joints.shape, "skin_backward", "joint gradient");
  if (!d_local_rot.empty())
    check_count(d_local_rot.numel(), d.nf * kJoints * 9, d_local_rot.shape, "skin_backward",
                "local rotation gradient");
  if (!v_posed.empty())
    check_count(v_posed.numel(), d.nf * d.n * 3, v_posed.shape, "skin_backward", "v_posed");
  nn::ArenaScope scope(scratch);
  const BodyModel& m = set.model();
  const bool blend_grad = blend && !d_local_rot.empty();
  const T* posed = nullptr;
  if (blend) {
    if (v_posed.empty()) {
      View<T> vp = scratch.alloc<T>({d.nf, d.n, 3});
      pose_blend_forward(vp, set, local_rot, d, scratch);
      posed = vp.data;
    } else {
      posed = v_posed.data;
    }
  }
  // d v_posed [F, n, 3] = (sum_j w_j G_j)^T dv, for the pose blend shape gradient.
  View<T> d_posed = blend_grad ? scratch.alloc<T>({d.nf, d.n * 3}) : View<T>();
  const float* rest = m.rest_vertices.data();
  const int32_t* ids = set.vertex_ids().data();
  const int32_t* offs = m.skin_offsets.data();
  const int32_t* sj = m.skin_joints.data();
  const float* sw = m.skin_weights.data();
  // One frame per task: each frame's joint sums are its own, so there is no cross-thread reduction.
#pragma omp parallel for schedule(static)
  for (int64_t f = 0; f < d.nf; ++f) {
    std::array<T, kJoints * 12> acc{};  // per joint: sum w dv x^T (9), sum w dv (3)
    const T* gf = global_rot.data + f * kJoints * 9;
    for (int64_t k = 0; k < d.n; ++k) {
      const int32_t v = ids[k];
      const T* dv = d_verts.data + (f * d.n + k) * 3;
      T x[3];
      for (int c = 0; c < 3; ++c) x[c] = posed ? posed[(f * d.n + k) * 3 + c] : T(rest[v * 3 + c]);
      T gb[9] = {};
      for (int32_t e = offs[v]; e < offs[v + 1]; ++e) {
        const T w = T(sw[e]);
        T* a = acc.data() + sj[e] * 12;
        for (int r = 0; r < 3; ++r) {
          const T wd = w * dv[r];
          for (int c = 0; c < 3; ++c) a[r * 3 + c] += wd * x[c];
          a[9 + r] += wd;
        }
        if (blend_grad) {
          const T* g = gf + sj[e] * 9;
          for (int i = 0; i < 9; ++i) gb[i] += w * g[i];
        }
      }
      if (blend_grad) mat3_tvec(d_posed.data + f * d.n * 3 + k * 3, gb, dv);
    }
    for (int j = 0; j < kJoints; ++j) {
      const T* a = acc.data() + j * 12;
      // v = G (x - J) + p: dG = sum w dv (x - J)^T, dp = sum w dv.
      if (!d_global_rot.empty()) {
        T* dg = d_global_rot.data + (f * kJoints + j) * 9;
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) dg[r * 3 + c] = a[r * 3 + c] - a[9 + r] * T(m.rest_joints[j * 3 + c]);
      }
      if (!d_joints.empty())
        for (int r = 0; r < 3; ++r) d_joints.data[(f * kJoints + j) * 3 + r] = a[9 + r];
    }
  }
  if (d_local_rot.empty()) return;
  std::fill(d_local_rot.begin(), d_local_rot.end(), T(0));
  if (!blend_grad) return;
  // d feat [F, 459] = d_posed [F, 3n] . dirs [3n, 459], in kGroups fixed partial sums of vertex blocks.
  const T* dirs = dirs_as<T>(set, scratch);
  View<T> part = scratch.zeros<T>({kGroups, d.nf, kPoseFeatures});
  const int64_t nb = blocks(d.n), ld = d.n * 3;
#pragma omp parallel for schedule(dynamic)
  for (int64_t g = 0; g < kGroups; ++g)
    for (int64_t b = nb * g / kGroups; b < nb * (g + 1) / kGroups; ++b) {
      const int64_t k0 = b * kBlock, cnt = std::min(kBlock, d.n - k0);
      nn::gemm<T>(nn::Op::N, nn::Op::N, T(1), {d_posed.data + k0 * 3, d.nf, cnt * 3, ld},
                  {dirs + k0 * 3 * kPoseFeatures, cnt * 3, kPoseFeatures, kPoseFeatures}, T(1),
                  {part.data + g * d.nf * kPoseFeatures, d.nf, kPoseFeatures, kPoseFeatures});
    }
  for (int64_t f = 0; f < d.nf; ++f) {
    T* dl = d_local_rot.data + f * kJoints * 9 + 9;
    for (int64_t g = 0; g < kGroups; ++g) {
      const T* p = part.data + (g * d.nf + f) * kPoseFeatures;
      for (int64_t i = 0; i < kPoseFeatures; ++i) dl[i] += p[i];
    }
  }
}

#define HOI_INSTANTIATE(T)                                                                                   \
  template void skin_forward<T>(View<T>, View<T>, const SkinSet&, CView<T>, CView<T>, CView<T>, nn::Arena&); \
  template void skin_backward<T>(View<T>, View<T>, View<T>, CView<T>, const SkinSet&, CView<T>, CView<T>,    \
                                 CView<T>, nn::Arena&);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::body
