// Finite-difference checks (double) of DNO's regularisers: the multi-scale decorrelation R(z) of a
// 100-frame z (padded to 128 with fixed noise) and the difference penalty ||z - z0||_2, weighted.
#include <gtest/gtest.h>

#include <cmath>

#include "dno/decorrelation.h"
#include "dno/optimizer.h"
#include "support/gradcheck.h"

namespace hoidini::test {
namespace {

using nn::CView;
using nn::View;

TEST(GradDno, RegularizersMatchFiniteDifferences) {
  for (const int64_t frames : {100, 64, 3}) {
    const int64_t C = 7, n = frames * C;
    nn::Rng rng(frames);
    std::vector<double> z(n), z0(n), grad(n, 0.0);
    // Correlated in time, so that every level's term is far from 0.
    for (int64_t t = 0; t < frames; ++t)
      for (int64_t c = 0; c < C; ++c) z[t * C + c] = std::sin(0.2 * t + c) + 0.3 * rng.normal();
    fill_normal(View<double>(z0.data(), {frames, C}), rng);
    dno::DnoOptions opt;
    opt.diff_penalty = 0.7;
    opt.decorrelate = 3.0;
    double diff = 0, decor = 0;
    auto loss = [&] {
      nn::Rng pad(99);
      std::vector<double> unused(n, 0.0);
      return dno::regularizers<double>(CView<double>(z.data(), {frames, C}), CView<double>(z0.data(), {frames, C}),
                                       opt, pad, View<double>(unused.data(), {frames, C}), diff, decor);
    };
    nn::Rng pad(99);
    dno::regularizers<double>(CView<double>(z.data(), {frames, C}), CView<double>(z0.data(), {frames, C}), opt, pad,
                              View<double>(grad.data(), {frames, C}), diff, decor);
    EXPECT_GT(decor, 1e-3) << frames;
    EXPECT_GT(diff, 1.0) << frames;
    EXPECT_EQ(check_gradients(loss, {{"z", View<double>(z.data(), {frames, C}), CView<double>(grad.data(), {frames, C})}}),
              "")
        << frames << " frames";
  }
}

}  // namespace
}  // namespace hoidini::test
