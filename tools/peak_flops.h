// The machine's measured single-precision FMA peak: a register-only loop of independent fused
// multiply-adds on the widest vectors the compiler targets, run on every OpenMP thread.
#pragma once

namespace hoidini::tools {

// GFLOP/s over all threads of the current OpenMP team size.
double measure_fma_peak_gflops(int threads);

}  // namespace hoidini::tools
