// Fixed-size 3x3 (row-major) and 3-vector kernels shared by the body code; small enough that the
// compiler unrolls them, which generic GEMMs do not do at this size.
#pragma once

namespace hoidini::body {

// c = a b (c must not alias a or b)
template <class T>
inline void mat3_mul(T* c, const T* a, const T* b) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      c[i * 3 + j] = a[i * 3] * b[j] + a[i * 3 + 1] * b[3 + j] + a[i * 3 + 2] * b[6 + j];
}
// c = a^T b
template <class T>
inline void mat3_mul_atb(T* c, const T* a, const T* b) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) c[i * 3 + j] = a[i] * b[j] + a[3 + i] * b[3 + j] + a[6 + i] * b[6 + j];
}
// c = a b^T
template <class T>
inline void mat3_mul_abt(T* c, const T* a, const T* b) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      c[i * 3 + j] = a[i * 3] * b[j * 3] + a[i * 3 + 1] * b[j * 3 + 1] + a[i * 3 + 2] * b[j * 3 + 2];
}
// y = a x
template <class T>
inline void mat3_vec(T* y, const T* a, const T* x) {
  for (int i = 0; i < 3; ++i) y[i] = a[i * 3] * x[0] + a[i * 3 + 1] * x[1] + a[i * 3 + 2] * x[2];
}
// y = a^T x
template <class T>
inline void mat3_tvec(T* y, const T* a, const T* x) {
  for (int i = 0; i < 3; ++i) y[i] = a[i] * x[0] + a[3 + i] * x[1] + a[6 + i] * x[2];
}

}  // namespace hoidini::body
