// The feature normaliser of spec 4: per-feature z-scores x~ = (x - mean) / std over all 721 values
// (contacts and local points included). A std below 1e-5 is replaced by 1 (the reference's rule: such
// a feature is only centred) or, for our own training, by 1e-5 (frozen, NormalizerStats::finish); the
// safe std is what is stored. The model works in normalised space and features are
// de-normalised only before decoding.
//
// In a model file the statistics are the float32 tensors "normalizer.mean" and "normalizer.std",
// [721] each (the prefix is reserved by nn/model_file.h).
#pragma once

#include <cstdint>
#include <vector>

#include "nn/safetensors.h"
#include "nn/tensor.h"

namespace hoidini::repr {

using nn::CView;
using nn::View;

inline constexpr double kNormalizerEps = 1e-5;
// A stored std that is the frozen rule's kNormalizerEps (a feature that never moved in the data).
inline bool frozen_std(float s) {
  return s <= static_cast<float>(kNormalizerEps) * 1.001f;
}
inline constexpr const char* kNormalizerMean = "normalizer.mean";
inline constexpr const char* kNormalizerStd = "normalizer.std";

class Normalizer {
 public:
  // Both [721], finite, std > 0; throws Error otherwise.
  Normalizer(std::vector<float> mean, std::vector<float> stddev);

  // The mean and unbiased (N - 1) std of frames [N, 721], N >= 2, with the eps rule.
  template <class T>
  static Normalizer fit(CView<T> frames);

  const std::vector<float>& mean() const { return mean_; }
  const std::vector<float>& stddev() const { return std_; }

  // [..., 721] element-wise; out may be x itself.
  template <class T>
  void normalize(View<T> out, CView<T> x) const;
  template <class T>
  void denormalize(View<T> out, CView<T> x) const;
  // The gradient through denormalize: dx = dy * std (dx may be dy itself).
  template <class T>
  void denormalize_backward(View<T> dx, CView<T> dy) const;

  void write_to(nn::SafeTensorsWriter& w) const;
  // Validated as the constructor validates; names the file and tensor on error.
  static Normalizer read(const nn::SafeTensorsFile& f);

 private:
  std::vector<float> mean_, std_;
};

// Statistics gathered batch by batch (training iterates a data loader), merged in double with Chan
// et al.'s pairwise formula so that no batch has to be kept.
class NormalizerStats {
 public:
  NormalizerStats();
  // frames [n, 721]
  template <class T>
  void add(CView<T> frames);
  int64_t count() const { return count_; }
  // Needs count() >= 2. A feature whose std is below kNormalizerEps is either only centred (std 1,
  // the reference's rule, kept for its statistics) or frozen (std kNormalizerEps): a model trained on
  // data where the feature never varies (e.g. the synthetic body never turns) then cannot make it
  // vary by an error of its own, which std 1 would pass through at full scale (docs/decisions.md).
  enum class Constant { Centred, Frozen };
  Normalizer finish(Constant constant = Constant::Centred) const;

 private:
  int64_t count_ = 0;
  std::vector<double> mean_, m2_;  // running mean and sum of squared deviations
};

}  // namespace hoidini::repr
