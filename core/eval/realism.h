// The paper's realism metrics (its Table 1, after IMoS and Action2Motion), over embeddings of the
// action classifier (action_classifier.h): FID between the generated and the real embeddings,
// diversity (the mean distance between two motions of any action) and multimodality (the mean
// distance between two motions of the same action). Both distances are averaged over every pair
// rather than over a random draw of pairs as Action2Motion does: the expectation that draw estimates,
// with no seed to report. docs/eval.md "Realism".
#pragma once

#include <cstdint>
#include <vector>

namespace hoidini::eval {

struct EmbeddingStats {
  std::vector<double> mean;        // [E]
  std::vector<double> covariance;  // [E, E], unbiased (n - 1); zero for one sample
  int64_t count = 0;
};

// x [n, E] row-major. Throws Error when n < 1.
EmbeddingStats embedding_stats(const std::vector<float>& x, int64_t n, int64_t dim);

// |m1 - m2|^2 + tr(C1 + C2 - 2 (C1^1/2 C2 C1^1/2)^1/2), the square roots of the symmetric PSD
// matrices by eigendecomposition (negative eigenvalues of round-off clamped to 0).
double frechet_distance(const EmbeddingStats& a, const EmbeddingStats& b);

// The mean Euclidean distance over every pair of rows of x [n, E]; 0 when n < 2.
double mean_pair_distance(const std::vector<float>& x, int64_t n, int64_t dim);

// The mean over the labels with at least two rows of mean_pair_distance within the label; 0 when
// no label has two. labels [n].
double multimodality(const std::vector<float>& x, const std::vector<int64_t>& labels, int64_t dim);

}  // namespace hoidini::eval
