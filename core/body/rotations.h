// Rotation conversions with PyTorch3D semantics (spec 1), each with its backward (vector-Jacobian
// product), so that decoded poses and their gradients match the reference implementation.
//
// Conventions: column vectors (v' = R v); matrices row-major 3x3 (9 values); quaternions (w, x, y, z);
// axis-angle = angle * unit axis; 6D = the first two ROWS of R; Euler angles in the order of the
// convention's letters, R = R_a0(e0) R_a1(e1) R_a2(e2) (ZYX: e = (z, y, x), R = Rz Ry Rx).
// Axis-angle <-> matrix is routed through quaternions, as PyTorch3D does.
//
// Two forms of every function, T = float or double:
//   per element: raw arrays, outputs first: f(out, in), f_backward(d_in, d_out, in);
//   batched:     views over any leading shape, f(View out, CView in), same argument order; sizes are
//                checked by element count (e.g. [F, 52, 3] axis-angle <-> [F, 52, 3, 3] matrices).
// A backward writes (never accumulates) the input gradient, recomputing what it needs from the input.
#pragma once

#include "nn/tensor.h"

namespace hoidini::body {

using nn::CView;
using nn::View;

// Below this angle the axis-angle <-> quaternion factor sin(theta/2)/theta is its Taylor form
// 1/2 - theta^2/48 (PyTorch3D).
inline constexpr double kSmallAngle = 1e-6;
// F.normalize's epsilon, used by the 6D Gram-Schmidt.
inline constexpr double kNormalizeEps = 1e-12;

enum class EulerOrder { ZYX, XYZ };

// ---- per element ----

// aa[3] -> q[4]
template <class T>
void axis_angle_to_quaternion(T* q, const T* aa);
template <class T>
void axis_angle_to_quaternion_backward(T* daa, const T* dq, const T* aa);

// q[4] (w >= 0 gives angles in [0, pi]) -> aa[3]
template <class T>
void quaternion_to_axis_angle(T* aa, const T* q);
template <class T>
void quaternion_to_axis_angle_backward(T* dq, const T* daa, const T* q);

// q[4], not necessarily unit (scaled by 2/|q|^2 as PyTorch3D does) -> r[9]
template <class T>
void quaternion_to_matrix(T* r, const T* q);
template <class T>
void quaternion_to_matrix_backward(T* dq, const T* dr, const T* q);

// r[9] -> q[4] with w >= 0: the "copysign" variant (sqrt of the positive part of the four diagonal
// combinations, signs of x, y, z from the off-diagonal differences). Its gradient is singular where a
// component is 0 (e.g. x, y, z at the identity), as PyTorch's is.
template <class T>
void matrix_to_quaternion(T* q, const T* r);
template <class T>
void matrix_to_quaternion_backward(T* dr, const T* dq, const T* r);

template <class T>
void axis_angle_to_matrix(T* r, const T* aa);
template <class T>
void axis_angle_to_matrix_backward(T* daa, const T* dr, const T* aa);

template <class T>
void matrix_to_axis_angle(T* aa, const T* r);
template <class T>
void matrix_to_axis_angle_backward(T* dr, const T* daa, const T* r);

// d6[6] -> r[9]: rows b1 = n(a1), b2 = n(a2 - (b1.a2) b1), b3 = b1 x b2, n(x) = x / max(|x|, eps).
template <class T>
void rotation_6d_to_matrix(T* r, const T* d6);
template <class T>
void rotation_6d_to_matrix_backward(T* dd6, const T* dr, const T* d6);

// r[9] -> d6[6] (the first two rows); the backward scatters dd6 into dr and zeroes the third row.
template <class T>
void matrix_to_rotation_6d(T* d6, const T* r);
template <class T>
void matrix_to_rotation_6d_backward(T* dr, const T* dd6);

// e[3] -> r[9]
template <class T>
void euler_to_matrix(T* r, const T* e, EulerOrder order);
template <class T>
void euler_to_matrix_backward(T* de, const T* dr, const T* e, EulerOrder order);

// r[9] -> e[3] (spec 1): ZYX z = atan2(R10, R00), y = asin(-R20), x = atan2(R21, R22);
// XYZ x = atan2(-R12, R22), y = asin(R02), z = atan2(-R01, R00). The asin argument is clamped to
// [-1, 1] (rounding can push it past 1 at gimbal lock); its gradient is 0 where |argument| >= 1.
template <class T>
void matrix_to_euler(T* e, const T* r, EulerOrder order);
template <class T>
void matrix_to_euler_backward(T* dr, const T* de, const T* r, EulerOrder order);

// r[9] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]; the backward returns d angle.
template <class T>
void rotation_z(T* r, T angle);
template <class T>
T rotation_z_backward(const T* dr, T angle);

// ---- batched over views (OpenMP over elements when there are many) ----

template <class T>
void axis_angle_to_quaternion(View<T> q, CView<T> aa);
template <class T>
void axis_angle_to_quaternion_backward(View<T> daa, CView<T> dq, CView<T> aa);
template <class T>
void quaternion_to_axis_angle(View<T> aa, CView<T> q);
template <class T>
void quaternion_to_axis_angle_backward(View<T> dq, CView<T> daa, CView<T> q);
template <class T>
void quaternion_to_matrix(View<T> r, CView<T> q);
template <class T>
void quaternion_to_matrix_backward(View<T> dq, CView<T> dr, CView<T> q);
template <class T>
void matrix_to_quaternion(View<T> q, CView<T> r);
template <class T>
void matrix_to_quaternion_backward(View<T> dr, CView<T> dq, CView<T> r);
template <class T>
void axis_angle_to_matrix(View<T> r, CView<T> aa);
template <class T>
void axis_angle_to_matrix_backward(View<T> daa, CView<T> dr, CView<T> aa);
template <class T>
void matrix_to_axis_angle(View<T> aa, CView<T> r);
template <class T>
void matrix_to_axis_angle_backward(View<T> dr, CView<T> daa, CView<T> r);
template <class T>
void rotation_6d_to_matrix(View<T> r, CView<T> d6);
template <class T>
void rotation_6d_to_matrix_backward(View<T> dd6, CView<T> dr, CView<T> d6);
template <class T>
void matrix_to_rotation_6d(View<T> d6, CView<T> r);
template <class T>
void matrix_to_rotation_6d_backward(View<T> dr, CView<T> dd6);
template <class T>
void euler_to_matrix(View<T> r, CView<T> e, EulerOrder order);
template <class T>
void euler_to_matrix_backward(View<T> de, CView<T> dr, CView<T> e, EulerOrder order);
template <class T>
void matrix_to_euler(View<T> e, CView<T> r, EulerOrder order);
template <class T>
void matrix_to_euler_backward(View<T> dr, CView<T> de, CView<T> r, EulerOrder order);
// angle [...] -> r [..., 3, 3]
template <class T>
void rotation_z(View<T> r, CView<T> angle);
template <class T>
void rotation_z_backward(View<T> dangle, CView<T> dr, CView<T> angle);

}  // namespace hoidini::body
