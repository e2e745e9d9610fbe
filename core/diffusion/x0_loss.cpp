#include "diffusion/x0_loss.h"

namespace hoidini::diffusion {

namespace {

// Checks the shapes; returns the number of values per sample.
template <class T>
int64_t check(nn::CView<T> pred, nn::CView<T> target, size_t batch) {
  HOI_CHECK(pred.shape == target.shape, "x0 loss: prediction ", pred.shape.str(), " and target ",
            target.shape.str(), " differ");
  HOI_CHECK(pred.shape.rank >= 1 && pred.shape[0] == static_cast<int64_t>(batch) && pred.numel() > 0,
            "x0 loss: ", batch, " loss values for a batch of shape ", pred.shape.str());
  return pred.numel() / pred.shape[0];
}

}  // namespace

template <class T>
void x0_loss(std::span<double> loss, nn::CView<T> pred, nn::CView<T> target) {
  const int64_t n = check(pred, target, loss.size());
  for (size_t b = 0; b < loss.size(); ++b) {
    double sum = 0;
    for (int64_t i = b * n; i < static_cast<int64_t>(b + 1) * n; ++i) {
      const double d = static_cast<double>(pred[i]) - target[i];
      sum += d * d;
    }
    loss[b] = sum / static_cast<double>(n);
  }
}

template <class T>
void x0_loss_backward(nn::View<T> d_pred, nn::CView<T> pred, nn::CView<T> target,
                      std::span<const double> d_loss) {
  const int64_t n = check(pred, target, d_loss.size());
  HOI_CHECK(d_pred.shape == pred.shape, "x0 loss backward: gradient shape ", d_pred.shape.str());
  for (size_t b = 0; b < d_loss.size(); ++b) {
    const double scale = 2 * d_loss[b] / static_cast<double>(n);
    for (int64_t i = b * n; i < static_cast<int64_t>(b + 1) * n; ++i)
      d_pred[i] = static_cast<T>(scale * (static_cast<double>(pred[i]) - target[i]));
  }
}

template void x0_loss<float>(std::span<double>, nn::CView<float>, nn::CView<float>);
template void x0_loss<double>(std::span<double>, nn::CView<double>, nn::CView<double>);
template void x0_loss_backward<float>(nn::View<float>, nn::CView<float>, nn::CView<float>,
                                      std::span<const double>);
template void x0_loss_backward<double>(nn::View<double>, nn::CView<double>, nn::CView<double>,
                                       std::span<const double>);

}  // namespace hoidini::diffusion
