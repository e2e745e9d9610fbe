#include "repr/normalizer.h"

#include <cmath>
#include <string>
#include <utility>

#include "repr/features.h"

namespace hoidini::repr {

namespace {

void validate(const std::vector<float>& mean, const std::vector<float>& stddev, const std::string& origin) {
  HOI_CHECK(
      mean.size() == static_cast<size_t>(kFeatureDim) && stddev.size() == static_cast<size_t>(kFeatureDim),
      origin, ": normaliser mean and std hold ", mean.size(), " and ", stddev.size(), " values, expected ",
      kFeatureDim);
  for (int64_t i = 0; i < kFeatureDim; ++i) {
    HOI_CHECK(std::isfinite(mean[i]), origin, ": normaliser mean[", i, "] = ", mean[i], " is not finite");
    HOI_CHECK(std::isfinite(stddev[i]) && stddev[i] > 0, origin, ": normaliser std[", i, "] = ", stddev[i],
              " is not a positive finite number");
  }
}

template <class X>
int64_t check_last_dim(const X& x, const char* what) {
  HOI_CHECK(x.numel() % kFeatureDim == 0, "normaliser ", what, ": ", x.shape.str(),
            " is not a whole number of 721-value frames");
  return x.numel();
}

}  // namespace

Normalizer::Normalizer(std::vector<float> mean, std::vector<float> stddev)
    : mean_(std::move(mean)), std_(std::move(stddev)) {
  validate(mean_, std_, "normaliser");
}

template <class T>
Normalizer Normalizer::fit(CView<T> frames) {
  NormalizerStats s;
  s.add(frames);
  return s.finish();
}

template <class T>
void Normalizer::normalize(View<T> out, CView<T> x) const {
  const int64_t n = check_last_dim(x, "input");
  HOI_CHECK(out.numel() == n, "normaliser: output ", out.shape.str(), " vs input ", x.shape.str());
  for (int64_t i = 0; i < n; ++i) {
    const int64_t k = i % kFeatureDim;
    out.data[i] = (x.data[i] - T(mean_[k])) / T(std_[k]);
  }
}

template <class T>
void Normalizer::denormalize(View<T> out, CView<T> x) const {
  const int64_t n = check_last_dim(x, "input");
  HOI_CHECK(out.numel() == n, "normaliser: output ", out.shape.str(), " vs input ", x.shape.str());
  for (int64_t i = 0; i < n; ++i) {
    const int64_t k = i % kFeatureDim;
    out.data[i] = x.data[i] * T(std_[k]) + T(mean_[k]);
  }
}

template <class T>
void Normalizer::denormalize_backward(View<T> dx, CView<T> dy) const {
  const int64_t n = check_last_dim(dy, "gradient");
  HOI_CHECK(dx.numel() == n, "normaliser: input gradient ", dx.shape.str(), " vs ", dy.shape.str());
  for (int64_t i = 0; i < n; ++i) dx.data[i] = dy.data[i] * T(std_[i % kFeatureDim]);
}

void Normalizer::write_to(nn::SafeTensorsWriter& w) const {
  w.add<float>(kNormalizerMean, CView<float>(mean_.data(), {kFeatureDim}));
  w.add<float>(kNormalizerStd, CView<float>(std_.data(), {kFeatureDim}));
}

Normalizer Normalizer::read(const nn::SafeTensorsFile& f) {
  std::vector<float> mean(kFeatureDim), stddev(kFeatureDim);
  f.copy_to<float>(kNormalizerMean, View<float>(mean.data(), {kFeatureDim}));
  f.copy_to<float>(kNormalizerStd, View<float>(stddev.data(), {kFeatureDim}));
  validate(mean, stddev, f.origin());
  return Normalizer(std::move(mean), std::move(stddev));
}

NormalizerStats::NormalizerStats() : mean_(kFeatureDim, 0.0), m2_(kFeatureDim, 0.0) {}

template <class T>
void NormalizerStats::add(CView<T> frames) {
  const int64_t n = check_last_dim(frames, "frames") / kFeatureDim;
  if (n == 0) return;
  // Two-pass mean and M2 of the batch, then the pairwise merge with what came before.
  std::vector<double> bm(kFeatureDim, 0.0), bm2(kFeatureDim, 0.0);
  for (int64_t r = 0; r < n; ++r)
    for (int64_t k = 0; k < kFeatureDim; ++k) bm[k] += frames.data[r * kFeatureDim + k];
  for (double& m : bm) m /= static_cast<double>(n);
  for (int64_t r = 0; r < n; ++r)
    for (int64_t k = 0; k < kFeatureDim; ++k) {
      const double d = frames.data[r * kFeatureDim + k] - bm[k];
      bm2[k] += d * d;
    }
  const double na = static_cast<double>(count_), nb = static_cast<double>(n), nt = na + nb;
  for (int64_t k = 0; k < kFeatureDim; ++k) {
    const double delta = bm[k] - mean_[k];
    mean_[k] += delta * nb / nt;
    m2_[k] += bm2[k] + delta * delta * na * nb / nt;
  }
  count_ += n;
}

Normalizer NormalizerStats::finish(Constant constant) const {
  HOI_CHECK(count_ >= 2, "normaliser statistics need at least 2 frames, got ", count_);
  std::vector<float> mean(kFeatureDim), stddev(kFeatureDim);
  for (int64_t k = 0; k < kFeatureDim; ++k) {
    const double sd = std::sqrt(m2_[k] / static_cast<double>(count_ - 1));
    mean[k] = static_cast<float>(mean_[k]);
    const double floor = constant == Constant::Centred ? 1.0 : kNormalizerEps;
    stddev[k] = static_cast<float>(sd < kNormalizerEps ? floor : sd);
  }
  return Normalizer(std::move(mean), std::move(stddev));
}

#define HOI_INSTANTIATE(T)                                                    \
  template Normalizer Normalizer::fit<T>(CView<T>);                           \
  template void Normalizer::normalize<T>(View<T>, CView<T>) const;            \
  template void Normalizer::denormalize<T>(View<T>, CView<T>) const;          \
  template void Normalizer::denormalize_backward<T>(View<T>, CView<T>) const; \
  template void NormalizerStats::add<T>(CView<T>);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::repr
