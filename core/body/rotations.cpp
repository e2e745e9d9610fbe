#include "body/rotations.h"

#include <cmath>

#include "body/mat3.h"

namespace hoidini::body {

namespace {

// sin(theta/2)/theta, PyTorch3D's small-angle branch included, and (when ds is given) its derivative
// with respect to theta.
template <class T>
T half_sin_ratio(T theta, T* ds = nullptr) {
  if (std::abs(theta) < T(kSmallAngle)) {
    if (ds) *ds = -theta / T(24);
    return T(0.5) - theta * theta / T(48);
  }
  const T s = std::sin(T(0.5) * theta) / theta;
  if (ds) *ds = (T(0.5) * std::cos(T(0.5) * theta) - s) / theta;
  return s;
}

// sqrt of the positive part; its derivative is 0 where the argument is not positive (as PyTorch's
// masked assignment gives).
template <class T>
T sqrt_positive_part(T x) {
  return x > T(0) ? std::sqrt(x) : T(0);
}
template <class T>
T sqrt_positive_part_grad(T x) {
  return x > T(0) ? T(0.5) / std::sqrt(x) : T(0);
}

// The gradient of atan2(y, x) scaled by g, added to *dy and *dx.
template <class T>
void atan2_backward(T g, T y, T x, T* dy, T* dx) {
  const T den = x * x + y * y;
  if (den == T(0)) return;
  *dy += g * x / den;
  *dx -= g * y / den;
}

template <class T>
T clamp_unit(T x) {
  return x > T(1) ? T(1) : (x < T(-1) ? T(-1) : x);
}
template <class T>
T asin_grad(T x) {
  return std::abs(x) < T(1) ? T(1) / std::sqrt(T(1) - x * x) : T(0);
}

// The rotation about axis 0/1/2 (x/y/z) and its derivative with respect to the angle.
template <class T>
void axis_rotation(T* m, int axis, T angle) {
  const T c = std::cos(angle), s = std::sin(angle);
  for (int i = 0; i < 9; ++i) m[i] = T(0);
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;  // the plane rotated, in cyclic order
  m[axis * 3 + axis] = T(1);
  m[a * 3 + a] = c;
  m[b * 3 + b] = c;
  m[a * 3 + b] = -s;
  m[b * 3 + a] = s;
}
template <class T>
T axis_rotation_backward(const T* dm, int axis, T angle) {
  const T c = std::cos(angle), s = std::sin(angle);
  const int a = (axis + 1) % 3, b = (axis + 2) % 3;
  return -s * (dm[a * 3 + a] + dm[b * 3 + b]) - c * dm[a * 3 + b] + c * dm[b * 3 + a];
}

constexpr int kEulerAxes[2][3] = {{2, 1, 0}, {0, 1, 2}};  // ZYX, XYZ
const int* euler_axes(EulerOrder order) {
  return kEulerAxes[order == EulerOrder::ZYX ? 0 : 1];
}

template <class T>
T dot3(const T* a, const T* b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
template <class T>
void cross3(T* c, const T* a, const T* b) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}
// F.normalize: y = x / max(|x|, eps); returns the denominator.
template <class T>
T normalize3(T* y, const T* x) {
  const T n = std::max(std::sqrt(dot3(x, x)), T(kNormalizeEps));
  for (int i = 0; i < 3; ++i) y[i] = x[i] / n;
  return n;
}
// The gradient of normalize3 at y = x / den, written to dx (may alias dy).
template <class T>
void normalize3_backward(T* dx, const T* dy, const T* y, T den) {
  // Below eps the denominator is the constant eps, so only the 1/eps scaling remains.
  const T p = den > T(kNormalizeEps) ? dot3(y, dy) : T(0);
  for (int i = 0; i < 3; ++i) dx[i] = (dy[i] - y[i] * p) / den;
}

}  // namespace

// ---- axis-angle <-> quaternion ----

template <class T>
void axis_angle_to_quaternion(T* q, const T* aa) {
  const T theta = std::sqrt(dot3(aa, aa));
  const T s = half_sin_ratio(theta);
  q[0] = std::cos(T(0.5) * theta);
  for (int i = 0; i < 3; ++i) q[i + 1] = aa[i] * s;
}

template <class T>
void axis_angle_to_quaternion_backward(T* daa, const T* dq, const T* aa) {
  const T theta = std::sqrt(dot3(aa, aa));
  T ds;
  const T s = half_sin_ratio(theta, &ds);
  // d cos(theta/2) / d aa = -sin(theta/2)/(2 theta) aa = -s/2 aa; d s / d aa = ds/theta aa (0 at 0,
  // where ds is 0 too).
  const T ds_over_theta = theta > T(0) ? ds / theta : T(0);
  const T g = dot3(dq + 1, aa) * ds_over_theta - T(0.5) * s * dq[0];
  for (int i = 0; i < 3; ++i) daa[i] = s * dq[i + 1] + g * aa[i];
}

template <class T>
void quaternion_to_axis_angle(T* aa, const T* q) {
  const T n = std::sqrt(dot3(q + 1, q + 1));
  const T s = half_sin_ratio(T(2) * std::atan2(n, q[0]));
  for (int i = 0; i < 3; ++i) aa[i] = q[i + 1] / s;
}

template <class T>
void quaternion_to_axis_angle_backward(T* dq, const T* daa, const T* q) {
  const T n = std::sqrt(dot3(q + 1, q + 1));
  T ds;
  const T s = half_sin_ratio(T(2) * std::atan2(n, q[0]), &ds);
  const T g_s = -dot3(daa, q + 1) / (s * s);
  const T g_half = T(2) * ds * g_s;  // angle = 2 * atan2(n, w)
  T g_n = 0, g_w = 0;
  atan2_backward(g_half, n, q[0], &g_n, &g_w);
  dq[0] = g_w;
  const T gn = n > T(0) ? g_n / n : T(0);
  for (int i = 0; i < 3; ++i) dq[i + 1] = daa[i] / s + gn * q[i + 1];
}

// ---- quaternion <-> matrix ----

template <class T>
void quaternion_to_matrix(T* m, const T* q) {
  const T r = q[0], i = q[1], j = q[2], k = q[3];
  const T ts = T(2) / (r * r + i * i + j * j + k * k);
  m[0] = T(1) - ts * (j * j + k * k);
  m[1] = ts * (i * j - k * r);
  m[2] = ts * (i * k + j * r);
  m[3] = ts * (i * j + k * r);
  m[4] = T(1) - ts * (i * i + k * k);
  m[5] = ts * (j * k - i * r);
  m[6] = ts * (i * k - j * r);
  m[7] = ts * (j * k + i * r);
  m[8] = T(1) - ts * (i * i + j * j);
}

template <class T>
void quaternion_to_matrix_backward(T* dq, const T* g, const T* q) {
  const T r = q[0], i = q[1], j = q[2], k = q[3];
  const T ts = T(2) / (r * r + i * i + j * j + k * k);
  // m = I + ts * P(q) with P bilinear; ts = 2/|q|^2 has d ts / d q = -ts^2 q.
  const T gp = -g[0] * (j * j + k * k) + g[1] * (i * j - k * r) + g[2] * (i * k + j * r) +
               g[3] * (i * j + k * r) - g[4] * (i * i + k * k) + g[5] * (j * k - i * r) +
               g[6] * (i * k - j * r) + g[7] * (j * k + i * r) - g[8] * (i * i + j * j);
  const T c = -ts * ts * gp;
  dq[0] = ts * (-k * g[1] + j * g[2] + k * g[3] - i * g[5] - j * g[6] + i * g[7]) + c * r;
  dq[1] = ts * (j * g[1] + k * g[2] + j * g[3] - T(2) * i * g[4] - r * g[5] + k * g[6] + r * g[7] -
                T(2) * i * g[8]) +
          c * i;
  dq[2] = ts * (-T(2) * j * g[0] + i * g[1] + r * g[2] + i * g[3] + k * g[5] - r * g[6] + k * g[7] -
                T(2) * j * g[8]) +
          c * j;
  dq[3] = ts * (-T(2) * k * g[0] - r * g[1] + i * g[2] + r * g[3] - T(2) * k * g[4] + j * g[5] + i * g[6] +
                j * g[7]) +
          c * k;
}

namespace {
// The four diagonal combinations 1 +- m00 +- m11 +- m22 of the copysign variant, and the
// off-diagonal differences that give the signs of x, y, z.
template <class T>
void quaternion_terms(T* arg, T* sign_src, const T* m) {
  arg[0] = T(1) + m[0] + m[4] + m[8];
  arg[1] = T(1) + m[0] - m[4] - m[8];
  arg[2] = T(1) - m[0] + m[4] - m[8];
  arg[3] = T(1) - m[0] - m[4] + m[8];
  sign_src[0] = m[7] - m[5];
  sign_src[1] = m[2] - m[6];
  sign_src[2] = m[3] - m[1];
}
constexpr int kDiagSigns[4][3] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
}  // namespace

template <class T>
void matrix_to_quaternion(T* q, const T* m) {
  T arg[4], sgn[3];
  quaternion_terms(arg, sgn, m);
  q[0] = T(0.5) * sqrt_positive_part(arg[0]);
  for (int c = 0; c < 3; ++c) {
    const T a = T(0.5) * sqrt_positive_part(arg[c + 1]);
    q[c + 1] = sgn[c] < T(0) ? -a : a;  // a >= 0, so PyTorch3D's _copysign reduces to this
  }
}

template <class T>
void matrix_to_quaternion_backward(T* dm, const T* dq, const T* m) {
  T arg[4], sgn[3];
  quaternion_terms(arg, sgn, m);
  for (int i = 0; i < 9; ++i) dm[i] = T(0);
  for (int c = 0; c < 4; ++c) {
    const T g = (c == 0 || sgn[c - 1] >= T(0)) ? dq[c] : -dq[c];
    const T ga = T(0.5) * g * sqrt_positive_part_grad(arg[c]);
    for (int d = 0; d < 3; ++d) dm[d * 4] += ga * T(kDiagSigns[c][d]);
  }
}

// ---- axis-angle <-> matrix (through quaternions) ----

template <class T>
void axis_angle_to_matrix(T* m, const T* aa) {
  T q[4];
  axis_angle_to_quaternion(q, aa);
  quaternion_to_matrix(m, q);
}

template <class T>
void axis_angle_to_matrix_backward(T* daa, const T* dm, const T* aa) {
  T q[4], dq[4];
  axis_angle_to_quaternion(q, aa);
  quaternion_to_matrix_backward(dq, dm, q);
  axis_angle_to_quaternion_backward(daa, dq, aa);
}

template <class T>
void matrix_to_axis_angle(T* aa, const T* m) {
  T q[4];
  matrix_to_quaternion(q, m);
  quaternion_to_axis_angle(aa, q);
}

template <class T>
void matrix_to_axis_angle_backward(T* dm, const T* daa, const T* m) {
  T q[4], dq[4];
  matrix_to_quaternion(q, m);
  quaternion_to_axis_angle_backward(dq, daa, q);
  matrix_to_quaternion_backward(dm, dq, m);
}

// ---- 6D ----

template <class T>
void rotation_6d_to_matrix(T* m, const T* d6) {
  const T* a2 = d6 + 3;
  T* b1 = m;
  T* b2 = m + 3;
  normalize3(b1, d6);
  const T c = dot3(b1, a2);
  T u[3];
  for (int i = 0; i < 3; ++i) u[i] = a2[i] - c * b1[i];
  normalize3(b2, u);
  cross3(m + 6, b1, b2);
}

template <class T>
void rotation_6d_to_matrix_backward(T* dd6, const T* g, const T* d6) {
  const T* a1 = d6;
  const T* a2 = d6 + 3;
  T b1[3], b2[3], u[3], t[3];
  const T n1 = normalize3(b1, a1);
  const T c = dot3(b1, a2);
  for (int i = 0; i < 3; ++i) u[i] = a2[i] - c * b1[i];
  const T n2 = normalize3(b2, u);
  // b3 = b1 x b2: d b1 += b2 x g3, d b2 += g3 x b1.
  T db1[3], db2[3];
  cross3(t, b2, g + 6);
  for (int i = 0; i < 3; ++i) db1[i] = g[i] + t[i];
  cross3(t, g + 6, b1);
  for (int i = 0; i < 3; ++i) db2[i] = g[3 + i] + t[i];
  T du[3];
  normalize3_backward(du, db2, b2, n2);
  // u = a2 - (b1.a2) b1.
  const T bdu = dot3(b1, du);
  for (int i = 0; i < 3; ++i) {
    dd6[3 + i] = du[i] - b1[i] * bdu;
    db1[i] -= c * du[i] + a2[i] * bdu;
  }
  normalize3_backward(dd6, db1, b1, n1);
}

template <class T>
void matrix_to_rotation_6d(T* d6, const T* m) {
  for (int i = 0; i < 6; ++i) d6[i] = m[i];
}

template <class T>
void matrix_to_rotation_6d_backward(T* dm, const T* dd6) {
  for (int i = 0; i < 6; ++i) dm[i] = dd6[i];
  for (int i = 6; i < 9; ++i) dm[i] = T(0);
}

// ---- Euler ----

template <class T>
void euler_to_matrix(T* m, const T* e, EulerOrder order) {
  const int* ax = euler_axes(order);
  T r0[9], r1[9], r2[9], t[9];
  axis_rotation(r0, ax[0], e[0]);
  axis_rotation(r1, ax[1], e[1]);
  axis_rotation(r2, ax[2], e[2]);
  mat3_mul(t, r0, r1);
  mat3_mul(m, t, r2);
}

template <class T>
void euler_to_matrix_backward(T* de, const T* g, const T* e, EulerOrder order) {
  const int* ax = euler_axes(order);
  T r0[9], r1[9], r2[9], r01[9], r12[9], t[9], d[9];
  axis_rotation(r0, ax[0], e[0]);
  axis_rotation(r1, ax[1], e[1]);
  axis_rotation(r2, ax[2], e[2]);
  mat3_mul(r01, r0, r1);
  mat3_mul(r12, r1, r2);
  mat3_mul_abt(d, g, r12);  // dR0 = G (R1 R2)^T
  de[0] = axis_rotation_backward(d, ax[0], e[0]);
  mat3_mul_atb(t, r0, g);  // dR1 = R0^T G R2^T
  mat3_mul_abt(d, t, r2);
  de[1] = axis_rotation_backward(d, ax[1], e[1]);
  mat3_mul_atb(d, r01, g);  // dR2 = (R0 R1)^T G
  de[2] = axis_rotation_backward(d, ax[2], e[2]);
}

template <class T>
void matrix_to_euler(T* e, const T* m, EulerOrder order) {
  if (order == EulerOrder::ZYX) {
    e[0] = std::atan2(m[3], m[0]);
    e[1] = std::asin(clamp_unit(-m[6]));
    e[2] = std::atan2(m[7], m[8]);
  } else {
    e[0] = std::atan2(-m[5], m[8]);
    e[1] = std::asin(clamp_unit(m[2]));
    e[2] = std::atan2(-m[1], m[0]);
  }
}

template <class T>
void matrix_to_euler_backward(T* dm, const T* de, const T* m, EulerOrder order) {
  for (int i = 0; i < 9; ++i) dm[i] = T(0);
  if (order == EulerOrder::ZYX) {
    atan2_backward(de[0], m[3], m[0], &dm[3], &dm[0]);
    dm[6] = -de[1] * asin_grad(-m[6]);
    atan2_backward(de[2], m[7], m[8], &dm[7], &dm[8]);
  } else {
    T d_neg = 0;
    atan2_backward(de[0], -m[5], m[8], &d_neg, &dm[8]);
    dm[5] = -d_neg;
    dm[2] = de[1] * asin_grad(m[2]);
    d_neg = 0;
    atan2_backward(de[2], -m[1], m[0], &d_neg, &dm[0]);
    dm[1] = -d_neg;
  }
}

template <class T>
void rotation_z(T* m, T angle) {
  axis_rotation(m, 2, angle);
}

template <class T>
T rotation_z_backward(const T* dm, T angle) {
  return axis_rotation_backward(dm, 2, angle);
}

// ---- batched ----

namespace {

constexpr int64_t kParallelMin = 2048;  // elements; below this the OpenMP start-up costs more

// The element count n of a batch whose input has n * in_size and output n * out_size values.
template <class A, class B>
int64_t batch_count(const A& out, int64_t out_size, const B& in, int64_t in_size, const char* what) {
  HOI_CHECK(in.numel() % in_size == 0 && out.numel() == in.numel() / in_size * out_size, what, ": input ",
            in.shape.str(), " and output ", out.shape.str(), " do not hold the same number of ", in_size,
            "- and ", out_size, "-value elements");
  return in.numel() / in_size;
}

template <class F>
void for_each_element(int64_t n, const F& f) {
#pragma omp parallel for schedule(static) if (n > kParallelMin)
  for (int64_t i = 0; i < n; ++i) f(i);
}

}  // namespace

// out = f(in) per element; backward din = f_backward(dout, in).
#define HOI_BATCHED(name, in_size, out_size)                                                           \
  template <class T>                                                                                   \
  void name(View<T> out, CView<T> in) {                                                                \
    const int64_t n = batch_count(out, out_size, in, in_size, #name);                                  \
    for_each_element(n, [&](int64_t i) { name(out.data + i * (out_size), in.data + i * (in_size)); }); \
  }                                                                                                    \
  template <class T>                                                                                   \
  void name##_backward(View<T> din, CView<T> dout, CView<T> in) {                                      \
    const int64_t n = batch_count(dout, out_size, in, in_size, #name "_backward");                     \
    HOI_CHECK(din.numel() == in.numel(), #name "_backward: gradient ", din.shape.str(), " vs input ",  \
              in.shape.str());                                                                         \
    for_each_element(n, [&](int64_t i) {                                                               \
      name##_backward(din.data + i * (in_size), dout.data + i * (out_size), in.data + i * (in_size));  \
    });                                                                                                \
  }
HOI_BATCHED(axis_angle_to_quaternion, 3, 4)
HOI_BATCHED(quaternion_to_axis_angle, 4, 3)
HOI_BATCHED(quaternion_to_matrix, 4, 9)
HOI_BATCHED(matrix_to_quaternion, 9, 4)
HOI_BATCHED(axis_angle_to_matrix, 3, 9)
HOI_BATCHED(matrix_to_axis_angle, 9, 3)
HOI_BATCHED(rotation_6d_to_matrix, 6, 9)
#undef HOI_BATCHED

template <class T>
void matrix_to_rotation_6d(View<T> d6, CView<T> m) {
  const int64_t n = batch_count(d6, 6, m, 9, "matrix_to_rotation_6d");
  for_each_element(n, [&](int64_t i) { matrix_to_rotation_6d(d6.data + i * 6, m.data + i * 9); });
}
template <class T>
void matrix_to_rotation_6d_backward(View<T> dm, CView<T> dd6) {
  const int64_t n = batch_count(dd6, 6, dm, 9, "matrix_to_rotation_6d_backward");
  for_each_element(n, [&](int64_t i) { matrix_to_rotation_6d_backward(dm.data + i * 9, dd6.data + i * 6); });
}

template <class T>
void euler_to_matrix(View<T> m, CView<T> e, EulerOrder order) {
  const int64_t n = batch_count(m, 9, e, 3, "euler_to_matrix");
  for_each_element(n, [&](int64_t i) { euler_to_matrix(m.data + i * 9, e.data + i * 3, order); });
}
template <class T>
void euler_to_matrix_backward(View<T> de, CView<T> dm, CView<T> e, EulerOrder order) {
  const int64_t n = batch_count(dm, 9, e, 3, "euler_to_matrix_backward");
  HOI_CHECK(de.numel() == e.numel(), "euler_to_matrix_backward: gradient ", de.shape.str(), " vs input ",
            e.shape.str());
  for_each_element(n, [&](int64_t i) {
    euler_to_matrix_backward(de.data + i * 3, dm.data + i * 9, e.data + i * 3, order);
  });
}
template <class T>
void matrix_to_euler(View<T> e, CView<T> m, EulerOrder order) {
  const int64_t n = batch_count(e, 3, m, 9, "matrix_to_euler");
  for_each_element(n, [&](int64_t i) { matrix_to_euler(e.data + i * 3, m.data + i * 9, order); });
}
template <class T>
void matrix_to_euler_backward(View<T> dm, CView<T> de, CView<T> m, EulerOrder order) {
  const int64_t n = batch_count(de, 3, m, 9, "matrix_to_euler_backward");
  HOI_CHECK(dm.numel() == m.numel(), "matrix_to_euler_backward: gradient ", dm.shape.str(), " vs input ",
            m.shape.str());
  for_each_element(n, [&](int64_t i) {
    matrix_to_euler_backward(dm.data + i * 9, de.data + i * 3, m.data + i * 9, order);
  });
}

template <class T>
void rotation_z(View<T> m, CView<T> angle) {
  const int64_t n = batch_count(m, 9, angle, 1, "rotation_z");
  for_each_element(n, [&](int64_t i) { rotation_z(m.data + i * 9, angle.data[i]); });
}
template <class T>
void rotation_z_backward(View<T> dangle, CView<T> dm, CView<T> angle) {
  const int64_t n = batch_count(dm, 9, angle, 1, "rotation_z_backward");
  HOI_CHECK(dangle.numel() == n, "rotation_z_backward: gradient ", dangle.shape.str(), " vs angles ",
            angle.shape.str());
  for_each_element(n,
                   [&](int64_t i) { dangle.data[i] = rotation_z_backward(dm.data + i * 9, angle.data[i]); });
}

#define HOI_INSTANTIATE_PAIR(T, name)                       \
  template void name<T>(T*, const T*);                      \
  template void name##_backward<T>(T*, const T*, const T*); \
  template void name<T>(View<T>, CView<T>);                 \
  template void name##_backward<T>(View<T>, CView<T>, CView<T>);
#define HOI_INSTANTIATE(T)                                                            \
  HOI_INSTANTIATE_PAIR(T, axis_angle_to_quaternion)                                   \
  HOI_INSTANTIATE_PAIR(T, quaternion_to_axis_angle)                                   \
  HOI_INSTANTIATE_PAIR(T, quaternion_to_matrix)                                       \
  HOI_INSTANTIATE_PAIR(T, matrix_to_quaternion)                                       \
  HOI_INSTANTIATE_PAIR(T, axis_angle_to_matrix)                                       \
  HOI_INSTANTIATE_PAIR(T, matrix_to_axis_angle)                                       \
  HOI_INSTANTIATE_PAIR(T, rotation_6d_to_matrix)                                      \
  template void matrix_to_rotation_6d<T>(T*, const T*);                               \
  template void matrix_to_rotation_6d_backward<T>(T*, const T*);                      \
  template void matrix_to_rotation_6d<T>(View<T>, CView<T>);                          \
  template void matrix_to_rotation_6d_backward<T>(View<T>, CView<T>);                 \
  template void euler_to_matrix<T>(T*, const T*, EulerOrder);                         \
  template void euler_to_matrix_backward<T>(T*, const T*, const T*, EulerOrder);      \
  template void euler_to_matrix<T>(View<T>, CView<T>, EulerOrder);                    \
  template void euler_to_matrix_backward<T>(View<T>, CView<T>, CView<T>, EulerOrder); \
  template void matrix_to_euler<T>(T*, const T*, EulerOrder);                         \
  template void matrix_to_euler_backward<T>(T*, const T*, const T*, EulerOrder);      \
  template void matrix_to_euler<T>(View<T>, CView<T>, EulerOrder);                    \
  template void matrix_to_euler_backward<T>(View<T>, CView<T>, CView<T>, EulerOrder); \
  template void rotation_z<T>(T*, T);                                                 \
  template T rotation_z_backward<T>(const T*, T);                                     \
  template void rotation_z<T>(View<T>, CView<T>);                                     \
  template void rotation_z_backward<T>(View<T>, CView<T>, CView<T>);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE
#undef HOI_INSTANTIATE_PAIR

}  // namespace hoidini::body
