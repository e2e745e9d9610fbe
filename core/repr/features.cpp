#include "repr/features.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "body/mat3.h"
#include "body/rotations.h"

namespace hoidini::repr {

namespace {

using body::EulerOrder;
using body::kAnchors;
using body::kJoints;

int64_t frame_count(const nn::Shape& features, const char* what) {
  HOI_CHECK(features.numel() > 0 && features.numel() % kFeatureDim == 0, what, ": features ", features.str(),
            ", expected [F, 721]");
  return features.numel() / kFeatureDim;
}

// A field that must hold exactly `want` values (or be empty, when optional).
template <class V>
void check_field(const V& v, int64_t want, bool optional, const char* what, const char* field) {
  if (optional && v.empty()) return;
  HOI_CHECK(!v.empty(), what, ": ", field, " is missing (expected ", want, " values)");
  HOI_CHECK(v.numel() == want, what, ": ", field, " ", v.shape.str(), " holds ", v.numel(),
            " values, expected ", want);
}

template <class T>
void check_motion(const Motion<T>& m, int64_t nf, bool optional, const char* what) {
  check_field(m.trans, nf * 3, optional, what, "trans");
  check_field(m.joints, nf * kJoints * 3, optional, what, "joints");
  check_field(m.object_rot, nf * 9, optional, what, "object_rot");
  check_field(m.object_trans, nf * 3, optional, what, "object_trans");
  check_field(m.contacts, nf * kAnchors, optional, what, "contacts");
  check_field(m.local_points, nf * kAnchors * 3, optional, what, "local_points");
}

template <class T>
void check_tfm(CView<T> tfm, const char* what) {
  HOI_CHECK(tfm.empty() || tfm.numel() == 16, what, ": transform ", tfm.shape.str(), ", expected [4, 4]");
}

// The rotation and translation of a 4x4 transform (the identity when it is empty).
template <class T>
struct Rigid {
  T r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  T t[3] = {0, 0, 0};
  bool identity = true;
  explicit Rigid(CView<T> tfm) {
    if (tfm.empty()) return;
    identity = false;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) r[i * 3 + j] = tfm.data[i * 4 + j];
      t[i] = tfm.data[i * 4 + 3];
    }
  }
};

// (x, y) rotated by the heading with cosine c and sine s (rot2) and by its inverse (rot2t).
template <class T>
void rot2(T* out, T c, T s, const T* v) {
  out[0] = c * v[0] - s * v[1];
  out[1] = s * v[0] + c * v[1];
}
template <class T>
void rot2t(T* out, T c, T s, const T* v) {
  out[0] = c * v[0] + s * v[1];
  out[1] = -s * v[0] + c * v[1];
}
// d/dpsi of g . rot2(psi) v = g . (-y', x') with (x', y') = rot2(psi) v.
template <class T>
T rot2_angle_grad(T c, T s, const T* v, const T* g) {
  T r[2];
  rot2(r, c, s, v);
  return g[1] * r[0] - g[0] * r[1];
}

template <class T>
T wrap_angle(T a) {
  return std::remainder(a, T(2 * std::numbers::pi));
}

// One step of the root integrators of spec 3.3 steps 1-2: psi_{f+1} = psi_f + root_rot_vel_f and
// tau_{f+1} = tau_f + Rz(psi_f) root_lin_vel_f (the last frame's velocities are dummies).
template <class T>
void step_root(T& psi, T* tau, const T* xf) {
  T v[2];
  rot2(v, std::cos(psi), std::sin(psi), xf + kRootLinVel.begin);
  psi += xf[kRootRotVel.begin];
  tau[0] += v[0];
  tau[1] += v[1];
}

// psi [F] and tau [F, 2] of every frame, from psi_0 = 0 and tau_0 = 0.
template <class T>
void integrate_root(T* psi, T* tau, const T* x, int64_t nf) {
  T p = 0, t[2] = {0, 0};
  for (int64_t f = 0; f < nf; ++f) {
    psi[f] = p;
    tau[f * 2] = t[0];
    tau[f * 2 + 1] = t[1];
    step_root(p, t, x + f * kFeatureDim);
  }
}

// The root rotation's pieces of spec 3.3 step 4: m = 6D -> matrix of the predicted root, e its Euler
// ZYX angles with the yaw zeroed, tilt = Ry(beta) Rx(gamma), yaw = Rz(psi).
template <class T>
struct RootPieces {
  T m[9], e[3], tilt[9], yaw[9];
  RootPieces(const T* d6, T psi) {
    body::rotation_6d_to_matrix(m, d6);
    body::matrix_to_euler(e, m, EulerOrder::ZYX);
    e[0] = T(0);
    body::euler_to_matrix(tilt, e, EulerOrder::ZYX);
    body::rotation_z(yaw, psi);
  }
};

// World root orientation Rg Rz(psi) Ry(beta) Rx(gamma).
template <class T>
void root_orientation(T* out, const T* d6, T psi, const Rigid<T>& g) {
  const RootPieces<T> p(d6, psi);
  if (g.identity) {
    body::mat3_mul(out, p.yaw, p.tilt);
    return;
  }
  T r0[9];
  body::mat3_mul(r0, p.yaw, p.tilt);
  body::mat3_mul(out, g.r, r0);
}

template <class T>
void apply_rigid(T* out, const Rigid<T>& g, const T* p) {
  body::mat3_vec(out, g.r, p);
  for (int i = 0; i < 3; ++i) out[i] += g.t[i];
}

template <class T>
void transpose3(T* out, const T* r) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out[i * 3 + j] = r[j * 3 + i];
}

}  // namespace

// ---- encode ----

template <class T>
void encode(View<T> features, View<T> tfms, const Motion<const T>& m) {
  const char* what = "feature encode";
  const int64_t nf = frame_count(features.shape, what);
  HOI_CHECK(nf >= 3, what, ": needs at least 3 frames for the extrapolated velocities, got ", nf);
  const bool axis_angle = m.local_rot.numel() == nf * kJoints * 3;
  HOI_CHECK(axis_angle || m.local_rot.numel() == nf * kJoints * 9, what, ": rotations ",
            m.local_rot.shape.str(), ", expected [F, 52, 3, 3] or axis-angle [F, 52, 3] for F = ", nf);
  check_motion(m, nf, false, what);
  check_field(tfms, nf * 16, true, what, "tfms");

  const T* jt = m.joints.data;
  T ground = jt[2];
  for (int64_t i = 0; i < nf * kJoints; ++i) ground = std::min(ground, jt[i * 3 + 2]);
  for (int64_t f = 0; f < nf; ++f)
    for (int i = 0; i < 3; ++i) {
      const T p = jt[f * kJoints * 3 + i], t = m.trans.data[f * 3 + i];
      HOI_CHECK(std::abs(p - t) <= T(1e-4) * std::max(T(1), std::abs(p)), what, ": frame ", f,
                " trans differs from the pelvis joint (", t, " vs ", p,
                "): trans must be the pelvis position");
    }

  auto rotation = [&](T* r, int64_t f, int j) {
    const T* src = m.local_rot.data + (f * kJoints + j) * (axis_angle ? 3 : 9);
    if (axis_angle)
      body::axis_angle_to_matrix(r, src);
    else
      std::copy(src, src + 9, r);
  };
  auto heading = [&](int64_t f) {
    T r[9], e[3];
    rotation(r, f, 0);
    body::matrix_to_euler(e, r, EulerOrder::ZYX);
    return e[0];
  };
  // Velocities of frame f < F-1 are forward differences; the last one is extrapolated from the
  // last two (spec 3.2 steps 3 and 5). The yaw difference is wrapped to [-pi, pi] as the reference's
  // axis-angle of Rz(psi_{f+1}) Rz(psi_f)^T is.
  auto yaw_step = [&](int64_t f) { return wrap_angle(heading(f + 1) - heading(f)); };
  auto planar_step = [&](int64_t f, int i) {
    return jt[(f + 1) * kJoints * 3 + i] - jt[f * kJoints * 3 + i];
  };
  auto yaw_velocity = [&](int64_t f) {
    return f < nf - 1 ? yaw_step(f) : wrap_angle(2 * yaw_step(nf - 2) - yaw_step(nf - 3));
  };
  auto planar_velocity = [&](int64_t f, int i) {
    return f < nf - 1 ? planar_step(f, i) : 2 * planar_step(nf - 2, i) - planar_step(nf - 3, i);
  };

  for (int64_t f = 0; f < nf; ++f) {
    T* x = features.data + f * kFeatureDim;
    const T* jf = jt + f * kJoints * 3;
    T r[9], e[3];
    rotation(r, f, 0);
    body::matrix_to_euler(e, r, EulerOrder::ZYX);
    const T c = std::cos(e[0]), s = std::sin(e[0]);

    x[kRootHeight.begin] = jf[2] - ground;
    const T v[2] = {planar_velocity(f, 0), planar_velocity(f, 1)};
    rot2t(x + kRootLinVel.begin, c, s, v);
    x[kRootRotVel.begin] = yaw_velocity(f);

    // The root without its heading, Ry(beta) Rx(gamma), then the local rotations of joints 1..51.
    e[0] = T(0);
    body::euler_to_matrix(r, e, EulerOrder::ZYX);
    body::matrix_to_rotation_6d(x + kPoses.begin, r);
    for (int j = 1; j < kJoints; ++j) {
      rotation(r, f, j);
      body::matrix_to_rotation_6d(x + kPoses.begin + 6 * j, r);
    }
    for (int k = 1; k < kJoints; ++k) {
      T* o = x + kJointPositions.begin + 3 * (k - 1);
      const T d[2] = {jf[k * 3] - jf[0], jf[k * 3 + 1] - jf[1]};
      rot2t(o, c, s, d);
      o[2] = jf[k * 3 + 2] - jf[2];
    }

    std::copy_n(m.local_points.data + f * kAnchors * 3, kAnchors * 3, x + kLocalPoints.begin);
    std::copy_n(m.contacts.data + f * kAnchors, kAnchors, x + kContacts.begin);

    // 6D of R_ref = R^T: the first two rows of R^T are the first two columns of R.
    const T* ro = m.object_rot.data + f * 9;
    T* o6 = x + kObjectRot6d.begin;
    for (int i = 0; i < 3; ++i) {
      o6[i] = ro[i * 3];
      o6[3 + i] = ro[i * 3 + 1];
    }
    const T* to = m.object_trans.data;
    const int64_t fv = f < nf - 1 ? f : nf - 2;  // the last frame repeats the previous velocity
    for (int i = 0; i < 3; ++i) {
      x[kObjectTrans.begin + i] = to[f * 3 + i];
      x[kObjectVel.begin + i] = to[(fv + 1) * 3 + i] - to[fv * 3 + i];
    }

    if (!tfms.empty()) {
      T* t = tfms.data + f * 16;
      const T rows[16] = {c, -s, 0, jf[0], s, c, 0, jf[1], 0, 0, 1, ground, 0, 0, 0, 1};
      std::copy_n(rows, 16, t);
    }
  }
}

// ---- decode ----

template <class T>
void decode(const Motion<T>& out, CView<T> features, CView<T> tfm, nn::Arena& scratch) {
  const char* what = "feature decode";
  const int64_t nf = frame_count(features.shape, what);
  check_field(out.local_rot, nf * kJoints * 9, true, what, "local_rot");
  check_motion(out, nf, true, what);
  check_tfm(tfm, what);
  nn::ArenaScope scope(scratch);
  const T* x = features.data;
  T* psi = scratch.alloc<T>({nf}).data;
  T* tau = scratch.alloc<T>({nf, 2}).data;
  integrate_root(psi, tau, x, nf);
  const Rigid<T> g(tfm);

  for (int64_t f = 0; f < nf; ++f) {
    const T* xf = x + f * kFeatureDim;
    const T c = std::cos(psi[f]), s = std::sin(psi[f]);
    const T pelvis[3] = {tau[f * 2], tau[f * 2 + 1], xf[kRootHeight.begin]};
    if (!out.trans.empty()) apply_rigid(out.trans.data + f * 3, g, pelvis);
    if (!out.joints.empty()) {
      T* jo = out.joints.data + f * kJoints * 3;
      apply_rigid(jo, g, pelvis);
      for (int k = 1; k < kJoints; ++k) {
        const T* jl = xf + kJointPositions.begin + 3 * (k - 1);
        T p[3];
        rot2(p, c, s, jl);
        p[0] += pelvis[0];
        p[1] += pelvis[1];
        p[2] = jl[2] + pelvis[2];
        apply_rigid(jo + k * 3, g, p);
      }
    }
    if (!out.local_rot.empty()) {
      T* lr = out.local_rot.data + f * kJoints * 9;
      root_orientation(lr, xf + kPoses.begin, psi[f], g);
      for (int j = 1; j < kJoints; ++j) body::rotation_6d_to_matrix(lr + 9 * j, xf + kPoses.begin + 6 * j);
    }
    if (!out.object_rot.empty()) {
      T rref[9];
      body::rotation_6d_to_matrix(rref, xf + kObjectRot6d.begin);
      transpose3(out.object_rot.data + f * 9, rref);
    }
    if (!out.contacts.empty()) std::copy_n(xf + kContacts.begin, kAnchors, out.contacts.data + f * kAnchors);
    if (!out.local_points.empty())
      std::copy_n(xf + kLocalPoints.begin, kAnchors * 3, out.local_points.data + f * kAnchors * 3);
  }

  // vel_corr: p_0 = a_0, p_f = (1 - beta)(p_{f-1} + v_{f-1}) + beta a_f.
  if (!out.object_trans.empty()) {
    T* p = out.object_trans.data;
    const T beta = T(kVelCorrBeta);
    for (int i = 0; i < 3; ++i) p[i] = x[kObjectTrans.begin + i];
    for (int64_t f = 1; f < nf; ++f) {
      const T* xp = x + (f - 1) * kFeatureDim;
      for (int i = 0; i < 3; ++i)
        p[f * 3 + i] = (1 - beta) * (p[(f - 1) * 3 + i] + xp[kObjectVel.begin + i]) +
                       beta * x[f * kFeatureDim + kObjectTrans.begin + i];
    }
  }
}

template <class T>
void decode_backward(View<T> d_features, const Motion<const T>& d_out, CView<T> features, CView<T> tfm,
                     nn::Arena& scratch) {
  const char* what = "feature decode backward";
  const int64_t nf = frame_count(features.shape, what);
  check_field(d_features, nf * kFeatureDim, false, what, "d_features");
  check_field(d_out.local_rot, nf * kJoints * 9, true, what, "local_rot gradient");
  check_motion(d_out, nf, true, what);
  check_tfm(tfm, what);
  nn::ArenaScope scope(scratch);
  const T* x = features.data;
  T* psi = scratch.alloc<T>({nf}).data;
  T* tau = scratch.alloc<T>({nf, 2}).data;
  T* d_psi = scratch.alloc<T>({nf}).data;
  T* d_tau = scratch.alloc<T>({nf, 2}).data;
  integrate_root(psi, tau, x, nf);
  const Rigid<T> g(tfm);
  // The gradient of Rg p + tg with respect to p.
  auto untransform = [&](T* out, const T* gv) {
    if (g.identity)
      std::copy_n(gv, 3, out);
    else
      body::mat3_tvec(out, g.r, gv);
  };

  // Per frame: everything but what flows through the integrators, whose gradients to psi_f and tau_f
  // are collected for the reverse scan below.
  for (int64_t f = 0; f < nf; ++f) {
    const T* xf = x + f * kFeatureDim;
    T* d = d_features.data + f * kFeatureDim;
    std::fill_n(d, kFeatureDim, T(0));
    const T c = std::cos(psi[f]), s = std::sin(psi[f]);
    T dp = 0, dt[2] = {0, 0}, dh = 0;
    auto to_pelvis = [&](const T* gv) {
      dt[0] += gv[0];
      dt[1] += gv[1];
      dh += gv[2];
    };
    if (!d_out.trans.empty()) {
      T gv[3];
      untransform(gv, d_out.trans.data + f * 3);
      to_pelvis(gv);
    }
    if (!d_out.joints.empty()) {
      const T* gj = d_out.joints.data + f * kJoints * 3;
      T gv[3];
      untransform(gv, gj);
      to_pelvis(gv);
      for (int k = 1; k < kJoints; ++k) {
        untransform(gv, gj + k * 3);
        to_pelvis(gv);
        const int64_t o = kJointPositions.begin + 3 * (k - 1);
        rot2t(d + o, c, s, gv);
        d[o + 2] = gv[2];
        dp += rot2_angle_grad(c, s, xf + o, gv);
      }
    }
    d[kRootHeight.begin] = dh;
    if (!d_out.local_rot.empty()) {
      const T* gl = d_out.local_rot.data + f * kJoints * 9;
      // Root: R = Rg Rz(psi) E with E = Ry(beta) Rx(gamma) from the Euler angles of the 6D matrix.
      const RootPieces<T> rp(xf + kPoses.begin, psi[f]);
      T gr[9], d_yaw[9], d_tilt[9], de[3], dm[9];
      if (g.identity)
        std::copy_n(gl, 9, gr);
      else
        body::mat3_mul_atb(gr, g.r, gl);
      body::mat3_mul_abt(d_yaw, gr, rp.tilt);
      dp += body::rotation_z_backward(d_yaw, psi[f]);
      body::mat3_mul_atb(d_tilt, rp.yaw, gr);
      body::euler_to_matrix_backward(de, d_tilt, rp.e, EulerOrder::ZYX);
      de[0] = T(0);  // the predicted yaw is discarded
      body::matrix_to_euler_backward(dm, de, rp.m, EulerOrder::ZYX);
      body::rotation_6d_to_matrix_backward(d + kPoses.begin, dm, xf + kPoses.begin);
      for (int j = 1; j < kJoints; ++j)
        body::rotation_6d_to_matrix_backward(d + kPoses.begin + 6 * j, gl + 9 * j, xf + kPoses.begin + 6 * j);
    }
    if (!d_out.object_rot.empty()) {
      T dref[9];
      transpose3(dref, d_out.object_rot.data + f * 9);
      body::rotation_6d_to_matrix_backward(d + kObjectRot6d.begin, dref, xf + kObjectRot6d.begin);
    }
    if (!d_out.contacts.empty())
      std::copy_n(d_out.contacts.data + f * kAnchors, kAnchors, d + kContacts.begin);
    if (!d_out.local_points.empty())
      std::copy_n(d_out.local_points.data + f * kAnchors * 3, kAnchors * 3, d + kLocalPoints.begin);
    d_psi[f] = dp;
    d_tau[f * 2] = dt[0];
    d_tau[f * 2 + 1] = dt[1];
  }

  // Reverse scan of the integrators: root_lin_vel_f and root_rot_vel_f feed every later tau and psi,
  // so their adjoints are the sums over the later frames (zero for the dummy last frame).
  T sum_tau[2] = {0, 0}, sum_psi = 0;
  for (int64_t f = nf - 1; f >= 0; --f) {
    const T* xf = x + f * kFeatureDim;
    T* d = d_features.data + f * kFeatureDim;
    const T c = std::cos(psi[f]), s = std::sin(psi[f]);
    rot2t(d + kRootLinVel.begin, c, s, sum_tau);
    d_psi[f] += rot2_angle_grad(c, s, xf + kRootLinVel.begin, sum_tau);
    d[kRootRotVel.begin] = sum_psi;
    sum_tau[0] += d_tau[f * 2];
    sum_tau[1] += d_tau[f * 2 + 1];
    sum_psi += d_psi[f];
  }

  // vel_corr: the adjoint of p_f is G_f = dp_f + (1 - beta) G_{f+1}; a_f gets beta G_f (G_0 for f = 0)
  // and v_{f-1} gets (1 - beta) G_f.
  if (!d_out.object_trans.empty()) {
    const T beta = T(kVelCorrBeta);
    T acc[3] = {0, 0, 0};
    for (int64_t f = nf - 1; f >= 0; --f) {
      T* d = d_features.data + f * kFeatureDim;
      for (int i = 0; i < 3; ++i) {
        acc[i] = d_out.object_trans.data[f * 3 + i] + (1 - beta) * acc[i];
        d[kObjectTrans.begin + i] = f > 0 ? beta * acc[i] : acc[i];
      }
      if (f > 0)
        for (int i = 0; i < 3; ++i) d[kObjectVel.begin - kFeatureDim + i] = (1 - beta) * acc[i];
    }
  }
}

template <class T>
void root_transform(View<T> out, CView<T> features, CView<T> tfm, int64_t frame) {
  const char* what = "root transform";
  const int64_t nf = frame_count(features.shape, what);
  HOI_CHECK(frame >= 0 && frame < nf, what, ": frame ", frame, " outside [0, ", nf, ")");
  check_field(out, 16, false, what, "out");
  check_tfm(tfm, what);
  T psi = 0, tau[2] = {0, 0};
  for (int64_t f = 0; f < frame; ++f) step_root(psi, tau, features.data + f * kFeatureDim);
  const T* xf = features.data + frame * kFeatureDim;
  const Rigid<T> g(tfm);
  const T pelvis[3] = {tau[0], tau[1], xf[kRootHeight.begin]};
  T r[9], t[3];
  root_orientation(r, xf + kPoses.begin, psi, g);
  apply_rigid(t, g, pelvis);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out.data[i * 4 + j] = r[i * 3 + j];
    out.data[i * 4 + 3] = t[i];
    out.data[12 + i] = T(0);
  }
  out.data[15] = T(1);
}

#define HOI_INSTANTIATE(T)                                                                           \
  template void encode<T>(View<T>, View<T>, const Motion<const T>&);                                 \
  template void decode<T>(const Motion<T>&, CView<T>, CView<T>, nn::Arena&);                         \
  template void decode_backward<T>(View<T>, const Motion<const T>&, CView<T>, CView<T>, nn::Arena&); \
  template void root_transform<T>(View<T>, CView<T>, CView<T>, int64_t);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::repr
