#include "peak_flops.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdint>

namespace hoidini::tools {

namespace {
typedef float vec16 __attribute__((vector_size(64)));

// 12 independent accumulators hide the FMA latency; returns a value so the loop is not removed.
float fma_loop(int64_t iters) {
  vec16 acc[12];
  for (int i = 0; i < 12; ++i) acc[i] = vec16{} + 0.001f * static_cast<float>(i);
  const vec16 a = vec16{} + 0.999999f, b = vec16{} + 1e-7f;
  for (int64_t it = 0; it < iters; ++it)
    for (int i = 0; i < 12; ++i) acc[i] = acc[i] * a + b;
  float s = 0;
  for (int i = 0; i < 12; ++i)
    for (int k = 0; k < 16; ++k) s += acc[i][k];
  return s;
}
}  // namespace

double measure_fma_peak_gflops(int threads) {
  const int64_t iters = 20'000'000;
  volatile float sink = 0;
  fma_loop(iters / 20);  // warm up the clocks
  // Best of three: on a shared machine a run can lose its core for a while.
  double best = 0;
  for (int rep = 0; rep < 3; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
#pragma omp parallel num_threads(threads)
    {
      const float s = fma_loop(iters);
#pragma omp critical
      sink = sink + s;
    }
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::max(best, 2.0 * 16 * 12 * static_cast<double>(iters) * threads / sec / 1e9);
  }
  return best;
}

}  // namespace hoidini::tools
