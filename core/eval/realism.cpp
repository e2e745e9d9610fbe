#include "eval/realism.h"

#include <Eigen/Dense>
#include <cmath>
#include <map>

#include "nn/check.h"

namespace hoidini::eval {

namespace {

using Matrix = Eigen::MatrixXd;

Eigen::Map<const Matrix> as_matrix(const std::vector<double>& v, int64_t dim) {
  HOI_CHECK(int64_t(v.size()) == dim * dim, "realism: a covariance of ", v.size(), " values for dimension ",
            dim);
  return {v.data(), dim, dim};
}

// The eigendecomposition of a symmetric matrix (symmetrised against round-off); the square root of
// a symmetric PSD matrix, and the trace of that square root, from it.
Eigen::SelfAdjointEigenSolver<Matrix> eigen_of(const Matrix& m) {
  return Eigen::SelfAdjointEigenSolver<Matrix>(0.5 * (m + m.transpose()));
}

Matrix sqrt_psd(const Matrix& m) {
  const auto es = eigen_of(m);
  const Eigen::VectorXd s = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return es.eigenvectors() * s.asDiagonal() * es.eigenvectors().transpose();
}

double trace_sqrt_psd(const Matrix& m) {
  return eigen_of(m).eigenvalues().cwiseMax(0.0).cwiseSqrt().sum();
}

double row_distance(const float* a, const float* b, int64_t dim) {
  double s = 0;
  for (int64_t k = 0; k < dim; ++k) s += double(a[k] - b[k]) * double(a[k] - b[k]);
  return std::sqrt(s);
}

}  // namespace

EmbeddingStats embedding_stats(const std::vector<float>& x, int64_t n, int64_t dim) {
  HOI_CHECK(n >= 1 && int64_t(x.size()) == n * dim, "realism: ", x.size(), " values for ", n, " x ", dim,
            " embeddings (at least one)");
  EmbeddingStats s;
  s.count = n;
  s.mean.assign(dim, 0.0);
  s.covariance.assign(dim * dim, 0.0);
  for (int64_t i = 0; i < n; ++i)
    for (int64_t k = 0; k < dim; ++k) s.mean[k] += x[i * dim + k] / double(n);
  if (n < 2) return s;
  for (int64_t i = 0; i < n; ++i)
    for (int64_t a = 0; a < dim; ++a)
      for (int64_t b = 0; b < dim; ++b)
        s.covariance[a * dim + b] +=
            (x[i * dim + a] - s.mean[a]) * (x[i * dim + b] - s.mean[b]) / double(n - 1);
  return s;
}

double frechet_distance(const EmbeddingStats& a, const EmbeddingStats& b) {
  const int64_t dim = int64_t(a.mean.size());
  HOI_CHECK(dim > 0 && int64_t(b.mean.size()) == dim, "realism: embeddings of ", a.mean.size(), " and ",
            b.mean.size(), " values");
  const auto ca = as_matrix(a.covariance, dim), cb = as_matrix(b.covariance, dim);
  double d2 = 0;
  for (int64_t k = 0; k < dim; ++k) d2 += (a.mean[k] - b.mean[k]) * (a.mean[k] - b.mean[k]);
  const Matrix ha = sqrt_psd(ca);
  return d2 + ca.trace() + cb.trace() - 2 * trace_sqrt_psd(ha * cb * ha);
}

double mean_pair_distance(const std::vector<float>& x, int64_t n, int64_t dim) {
  HOI_CHECK(int64_t(x.size()) == n * dim, "realism: ", x.size(), " values for ", n, " x ", dim,
            " embeddings");
  if (n < 2) return 0;
  double sum = 0;
  for (int64_t i = 0; i < n; ++i)
    for (int64_t j = i + 1; j < n; ++j) sum += row_distance(&x[i * dim], &x[j * dim], dim);
  return sum / (0.5 * double(n) * double(n - 1));
}

double multimodality(const std::vector<float>& x, const std::vector<int64_t>& labels, int64_t dim) {
  const int64_t n = int64_t(labels.size());
  HOI_CHECK(int64_t(x.size()) == n * dim, "realism: ", x.size(), " values for ", n,
            " labelled embeddings of ", dim);
  std::map<int64_t, std::vector<float>> by;
  for (int64_t i = 0; i < n; ++i) by[labels[i]].insert(by[labels[i]].end(), &x[i * dim], &x[i * dim] + dim);
  double sum = 0;
  int used = 0;
  for (const auto& [label, rows] : by) {
    const int64_t m = int64_t(rows.size()) / dim;
    if (m < 2) continue;
    sum += mean_pair_distance(rows, m, dim);
    ++used;
  }
  return used ? sum / used : 0;
}

}  // namespace hoidini::eval
