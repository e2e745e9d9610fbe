// The engine's foundations: arena, parameter layout and store, binder, GEMM, random numbers and
// dropout masks.
#include <gtest/gtest.h>

#include "support/errors.h"

#include <omp.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "nn/arena.h"
#include "nn/dropout.h"
#include "nn/gemm.h"
#include "nn/param_store.h"
#include "nn/rng.h"

namespace hoidini::test {
namespace {

using nn::Arena;
using nn::Shape;
using nn::View;

bool aligned64(const void* p) {
  return reinterpret_cast<uintptr_t>(p) % 64 == 0;
}

// ---- Arena -------------------------------------------------------------------------------------

TEST(Arena, AlignsEveryAllocationTo64Bytes) {
  Arena a(4096);
  std::vector<std::byte*> ptrs;
  for (size_t bytes : {1, 3, 100, 65, 0, 64, 4000}) {
    auto* p = static_cast<std::byte*>(a.alloc_bytes(bytes));
    EXPECT_TRUE(aligned64(p)) << bytes;
    std::memset(p, 0xab, bytes);
    ptrs.push_back(p);
  }
  // Rounded up to 64 bytes each: 64 + 64 + 128 + 128 + 64 + 64 in the first block, 4000 in another.
  EXPECT_EQ(ptrs[1] - ptrs[0], 64);
  EXPECT_EQ(ptrs[3] - ptrs[2], 128);
  EXPECT_EQ(ptrs[4] - ptrs[3], 128);
  EXPECT_EQ(a.bytes_in_use(), 512u + 4032u);
  View<double> v = a.alloc<double>({3, 5});
  EXPECT_TRUE(aligned64(v.data));
  EXPECT_EQ(v.numel(), 15);
}

TEST(Arena, MarkAndResetReuseMemory) {
  Arena a(1024);
  void* first = a.alloc_bytes(512);
  const Arena::Mark m = a.mark();
  void* b1 = a.alloc_bytes(768);   // does not fit: a second block
  void* b2 = a.alloc_bytes(4096);  // larger than a block: a block of its own
  std::memset(first, 1, 512);
  std::memset(b1, 2, 768);
  std::memset(b2, 3, 4096);
  EXPECT_TRUE(aligned64(b2));
  EXPECT_EQ(a.bytes_in_use(), 512u + 768u + 4096u);
  EXPECT_EQ(a.high_water(), 512u + 768u + 4096u);
  const size_t cap = a.capacity();
  EXPECT_GE(cap, 1024u + 1024u + 4096u);

  // Blocks never move: earlier allocations are intact after later ones.
  EXPECT_EQ(static_cast<uint8_t*>(first)[511], 1);
  EXPECT_EQ(static_cast<uint8_t*>(b1)[767], 2);

  a.reset(m);
  EXPECT_EQ(a.bytes_in_use(), 512u);
  EXPECT_EQ(a.alloc_bytes(768), b1);
  EXPECT_EQ(a.alloc_bytes(4096), b2);
  EXPECT_EQ(a.capacity(), cap);  // nothing new was allocated
  a.reset(m);
  void* small = a.alloc_bytes(64);
  EXPECT_EQ(a.bytes_in_use(), 576u);
  EXPECT_EQ(a.high_water(), 512u + 768u + 4096u);  // the peak is remembered
  a.clear();
  EXPECT_EQ(a.bytes_in_use(), 0u);
  EXPECT_EQ(a.alloc_bytes(64), first);
  (void)small;
}

TEST(Arena, ScopeResetsAndZerosClearsReusedMemory) {
  Arena a(1 << 16);
  a.alloc_bytes(100);
  const size_t before = a.bytes_in_use();
  float* dirty;
  {
    nn::ArenaScope scope(a);
    View<float> v = a.alloc<float>({1000});
    for (float& x : v) x = 7.f;
    dirty = v.data;
    EXPECT_GT(a.bytes_in_use(), before);
  }
  EXPECT_EQ(a.bytes_in_use(), before);
  View<float> z = a.zeros<float>({1000});
  EXPECT_EQ(z.data, dirty);
  for (float x : z) ASSERT_EQ(x, 0.f);
}

TEST(Arena, LargeAllocations) {
  Arena a(1024);
  View<double> big = a.alloc<double>({1 << 20});  // 8 MiB from a 1 KiB-block arena
  EXPECT_TRUE(aligned64(big.data));
  for (int64_t i = 0; i < big.numel(); ++i) big[i] = static_cast<double>(i);
  View<double> next = a.alloc<double>({16});
  next[0] = -1;
  EXPECT_EQ(big[big.numel() - 1], static_cast<double>(big.numel() - 1));
  EXPECT_GE(a.high_water(), (size_t{1} << 23) + 128);
}

// ---- ParamLayout, ParamStore, Binder -------------------------------------------------------------

nn::ParamLayout small_layout() {
  nn::ParamLayout l;
  l.add("a", {1});
  l.add("b", {17});
  l.add("bn.running_mean", {2, 3}, /*trainable=*/false);
  l.add("d", Shape{});
  return l;
}

TEST(ParamLayout, OffsetsAre64ByteAligned) {
  const nn::ParamLayout l = small_layout();
  ASSERT_EQ(l.entries().size(), 4u);
  EXPECT_EQ(l.entries()[0].offset, 0);
  EXPECT_EQ(l.entries()[1].offset, 16);
  EXPECT_EQ(l.entries()[2].offset, 48);
  EXPECT_EQ(l.entries()[3].offset, 64);
  EXPECT_EQ(l.size(), 65);
  EXPECT_EQ(l.trainable_size(), 1 + 17 + 1);
  ASSERT_NE(l.find("b"), nullptr);
  EXPECT_EQ(l.find("b")->shape, (Shape{17}));
  EXPECT_EQ(l.find("c"), nullptr);
  nn::ParamStore<float> sf(l);
  nn::ParamStore<double> sd(l);
  for (size_t i = 0; i < l.entries().size(); ++i) {
    EXPECT_TRUE(aligned64(sf.at(i).data)) << i;
    EXPECT_TRUE(aligned64(sd.at(i).data)) << i;
  }
  for (int64_t i = 0; i < sf.size(); ++i) ASSERT_EQ(sf.data()[i], 0.f);  // zero-initialised
}

TEST(ParamLayout, RejectsDuplicatesAndComparesEntries) {
  nn::ParamLayout l = small_layout();
  const std::string e = error_of([&] { l.add("b", {3}); });
  EXPECT_TRUE(contains(e, "'b'")) << e;

  nn::ParamLayout other_shape, other_flag, other_name;
  other_shape.add("a", {2});
  other_flag.add("a", {1}, false);
  other_name.add("z", {1});
  nn::ParamLayout one;
  one.add("a", {1});
  EXPECT_TRUE(one == one);
  EXPECT_FALSE(one == other_shape);
  EXPECT_FALSE(one == other_flag);
  EXPECT_FALSE(one == other_name);
  EXPECT_FALSE(one == small_layout());
}

TEST(ParamStore, CopiesAreDeep) {
  nn::ParamStore<float> a(small_layout());
  for (int64_t i = 0; i < a.size(); ++i) a.data()[i] = static_cast<float>(i);
  nn::ParamStore<float> b(a);
  EXPECT_NE(b.data(), a.data());
  EXPECT_TRUE(b.layout() == a.layout());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(float) * a.size()), 0);
  a.get("b")[3] = -1.f;
  EXPECT_EQ(b.get("b")[3], 19.f);

  nn::ParamLayout tiny;
  tiny.add("x", {2});
  nn::ParamStore<float> c(tiny);
  c = a;
  EXPECT_TRUE(c.layout() == a.layout());
  EXPECT_EQ(c.get("b")[3], -1.f);
  a.get("b")[3] = 5.f;
  EXPECT_EQ(c.get("b")[3], -1.f);
  c = c;  // self-assignment keeps the values
  EXPECT_EQ(c.get("b")[3], -1.f);
}

TEST(Binder, DeclaresThenBindsAndChecksShapes) {
  auto bind = [](const nn::Binder<float>& b) {
    b.scope("enc").scope("lin").param("weight", {2, 3});
    return b.scope("enc").param("scale", {4}, /*trainable=*/false);
  };
  nn::ParamLayout layout;
  EXPECT_TRUE(bind(nn::Binder<float>(&layout)).empty());
  ASSERT_NE(layout.find("enc.lin.weight"), nullptr);
  EXPECT_FALSE(layout.find("enc.scale")->trainable);
  nn::ParamStore<float> store(layout);
  const View<float> scale = bind(nn::Binder<float>(&store));
  EXPECT_EQ(scale.data, store.get("enc.scale").data);
  EXPECT_EQ(scale.shape, (Shape{4}));

  std::string e = error_of([&] { nn::Binder<float>(&store).scope("enc.lin").param("weight", {3, 2}); });
  EXPECT_TRUE(contains(e, "enc.lin.weight") && contains(e, "[3, 2]") && contains(e, "[2, 3]")) << e;
  e = error_of([&] { nn::Binder<float>(&store).param("nope", {1}); });
  EXPECT_TRUE(contains(e, "'nope'")) << e;
}

// ---- GEMM ---------------------------------------------------------------------------------------

// A rows x cols matrix inside a buffer with leading dimension ld > cols; the padding holds a sentinel.
template <class T>
struct Padded {
  int64_t rows, cols, ld;
  std::vector<T> buf;
  Padded(int64_t r, int64_t c, int64_t pad, nn::Rng& rng, T sentinel)
      : rows(r), cols(c), ld(c + pad), buf(static_cast<size_t>(r * (c + pad)), sentinel) {
    for (int64_t i = 0; i < r; ++i)
      for (int64_t j = 0; j < c; ++j) at(i, j) = static_cast<T>(rng.uniform(-1, 1));
  }
  T& at(int64_t i, int64_t j) { return buf[i * ld + j]; }
  nn::MatRef<T> ref() { return {buf.data(), rows, cols, ld}; }
  nn::MatRef<const T> cref() { return {buf.data(), rows, cols, ld}; }
};

template <class T>
void check_gemm(nn::Op op_a, nn::Op op_b, int64_t m, int64_t n, int64_t k, T alpha, T beta) {
  SCOPED_TRACE(testing::Message() << "op_a " << (op_a == nn::Op::T ? "T" : "N") << " op_b "
                                  << (op_b == nn::Op::T ? "T" : "N") << " m " << m << " n " << n << " k " << k
                                  << " alpha " << alpha << " beta " << beta);
  nn::Rng rng(static_cast<uint64_t>(m * 131 + n * 17 + k));
  const T sentinel = T(1234.5);
  Padded<T> a = op_a == nn::Op::N ? Padded<T>(m, k, 3, rng, sentinel) : Padded<T>(k, m, 3, rng, sentinel);
  Padded<T> b = op_b == nn::Op::N ? Padded<T>(k, n, 5, rng, sentinel) : Padded<T>(n, k, 5, rng, sentinel);
  Padded<T> c(m, n, 2, rng, sentinel);
  // With beta = 0, C is not read (BLAS semantics): NaN in it must not leak into the result.
  if (beta == T(0))
    for (int64_t i = 0; i < m; ++i)
      for (int64_t j = 0; j < n; ++j) c.at(i, j) = std::numeric_limits<T>::quiet_NaN();
  Padded<T> c0 = c;
  nn::gemm<T>(op_a, op_b, alpha, a.cref(), b.cref(), beta, c.ref());
  const double tol = std::is_same_v<T, float> ? 1e-5 : 1e-13;
  for (int64_t i = 0; i < m; ++i)
    for (int64_t j = 0; j < n; ++j) {
      double s = 0, mag = 0;
      for (int64_t p = 0; p < k; ++p) {
        const double x = op_a == nn::Op::N ? a.at(i, p) : a.at(p, i);
        const double y = op_b == nn::Op::N ? b.at(p, j) : b.at(j, p);
        s += x * y;
        mag += std::abs(x * y);
      }
      const double want = alpha * s + (beta == T(0) ? 0.0 : beta * static_cast<double>(c0.at(i, j)));
      ASSERT_NEAR(c.at(i, j), want, tol * (1 + mag)) << "at (" << i << ", " << j << ")";
    }
  for (int64_t i = 0; i < m; ++i)
    for (int64_t j = n; j < c.ld; ++j) ASSERT_EQ(c.at(i, j), sentinel) << "padding of C was written";
}

template <class T>
void gemm_cases() {
  for (nn::Op op_a : {nn::Op::N, nn::Op::T})
    for (nn::Op op_b : {nn::Op::N, nn::Op::T}) {
      check_gemm<T>(op_a, op_b, 5, 7, 3, T(1), T(0));
      check_gemm<T>(op_a, op_b, 5, 7, 3, T(-0.5), T(1));
      check_gemm<T>(op_a, op_b, 1, 9, 4, T(2), T(0.75));
      check_gemm<T>(op_a, op_b, 70, 50, 90, T(1), T(0.25));  // large enough for Eigen's blocked kernels
    }
}

TEST(Gemm, AllOpCombinationsWithLeadingDimensionsFloat) {
  gemm_cases<float>();
}
TEST(Gemm, AllOpCombinationsWithLeadingDimensionsDouble) {
  gemm_cases<double>();
}

TEST(Gemm, EmptyInnerDimensionScalesC) {
  std::vector<double> c = {1, 2, 3, 4};
  const double dummy = 0;
  nn::gemm<double>(nn::Op::N, nn::Op::N, 1.0, {&dummy, 2, 0, 0}, {&dummy, 0, 2, 2}, 0.5, {c.data(), 2, 2, 2});
  EXPECT_EQ(c, (std::vector<double>{0.5, 1, 1.5, 2}));
  nn::gemm<double>(nn::Op::N, nn::Op::N, 1.0, {&dummy, 2, 0, 0}, {&dummy, 0, 2, 2}, 0.0, {c.data(), 2, 2, 2});
  EXPECT_EQ(c, (std::vector<double>{0, 0, 0, 0}));
}

TEST(Gemm, RejectsMismatchedShapes) {
  std::vector<float> a(6), b(6), c(4);
  // 2x3 * 2x3 (no transpose) does not fit.
  EXPECT_THROW(nn::gemm<float>(nn::Op::N, nn::Op::N, 1.f, {a.data(), 2, 3, 3}, {b.data(), 2, 3, 3}, 0.f,
                               {c.data(), 2, 2, 2}),
               Error);
  // 2x3 * (2x3)^T = 2x2 fits.
  EXPECT_NO_THROW(nn::gemm<float>(nn::Op::N, nn::Op::T, 1.f, {a.data(), 2, 3, 3}, {b.data(), 2, 3, 3}, 0.f,
                                  {c.data(), 2, 2, 2}));
}

TEST(Gemm, ColumnSumsAccumulate) {
  nn::Rng rng(3);
  Padded<double> a(4, 3, 2, rng, 1e6);
  std::vector<double> out = {1, 2, 3};
  nn::add_column_sums<double>(out.data(), a.cref());
  for (int64_t j = 0; j < 3; ++j) {
    double s = static_cast<double>(j + 1);
    for (int64_t i = 0; i < 4; ++i) s += a.at(i, j);
    EXPECT_NEAR(out[j], s, 1e-12);
  }
}

// ---- Rng, counter draws, dropout masks -------------------------------------------------------------

TEST(Rng, SeededSequencesRepeat) {
  nn::Rng a(42), b(42), c(43);
  int same_as_other_seed = 0;
  for (int i = 0; i < 1000; ++i) {
    const uint64_t x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    same_as_other_seed += x == c.next_u64();
  }
  EXPECT_EQ(same_as_other_seed, 0);
  nn::Rng d(7), e(7);
  for (int i = 0; i < 101; ++i) EXPECT_EQ(d.normal(), e.normal());  // odd count: the spare value too
}

TEST(Rng, NormalMoments) {
  nn::Rng rng(2024);
  const int n = 200000;
  double s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.normal();
    s1 += x;
    s2 += x * x;
    s3 += x * x * x;
    s4 += x * x * x * x;
  }
  // About 5 standard errors each: sqrt(Var(x^k) / n) with Var = 1, 2, 15, 96.
  EXPECT_NEAR(s1 / n, 0.0, 0.011);
  EXPECT_NEAR(s2 / n, 1.0, 0.016);
  EXPECT_NEAR(s3 / n, 0.0, 0.043);
  EXPECT_NEAR(s4 / n, 3.0, 0.11);
}

TEST(Rng, UniformRanges) {
  nn::Rng rng(5);
  std::vector<int> counts(10, 0);
  for (int i = 0; i < 20000; ++i) {
    const double u = rng.uniform();
    ASSERT_TRUE(u >= 0.0 && u < 1.0);
    const double v = rng.uniform(-2.0, 3.0);
    ASSERT_TRUE(v >= -2.0 && v < 3.0);
    const int64_t k = rng.uniform_int(10);
    ASSERT_TRUE(k >= 0 && k < 10);
    ++counts[k];
  }
  for (int c : counts) EXPECT_NEAR(c, 2000, 200);
}

TEST(CounterUniform, IndependentOfThreadCount) {
  const int64_t n = 100000;
  std::vector<double> serial(n), parallel(n);
  for (int64_t i = 0; i < n; ++i) serial[i] = nn::counter_uniform(99, static_cast<uint64_t>(i));
  for (int threads : {2, 3, 5}) {
#pragma omp parallel for schedule(dynamic, 97) num_threads(threads)
    for (int64_t i = 0; i < n; ++i) parallel[i] = nn::counter_uniform(99, static_cast<uint64_t>(i));
    EXPECT_EQ(parallel, serial) << threads << " threads";
  }
  double mean = 0;
  int same_other_key = 0;
  for (int64_t i = 0; i < n; ++i) {
    ASSERT_TRUE(serial[i] >= 0.0 && serial[i] < 1.0);
    mean += serial[i];
    same_other_key += serial[i] == nn::counter_uniform(100, static_cast<uint64_t>(i));
  }
  EXPECT_NEAR(mean / n, 0.5, 0.005);
  EXPECT_EQ(same_other_key, 0);

  // Dropout masks are drawn this way: the same with one thread or several (above the size at which
  // dropout_forward goes parallel).
  const int64_t m = 200000;
  std::vector<float> x(m, 1.f), y(m);
  std::vector<uint8_t> keep1(m), keep2(m);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  nn::dropout_forward<float>({y.data(), {m}}, {keep1.data(), {m}}, {x.data(), {m}}, 0.4, 7);
  omp_set_num_threads(2);
  nn::dropout_forward<float>({y.data(), {m}}, {keep2.data(), {m}}, {x.data(), {m}}, 0.4, 7);
  omp_set_num_threads(saved);
  EXPECT_EQ(keep1, keep2);
}

TEST(Dropout, MaskStatistics) {
  const int64_t n = 100000;
  std::vector<double> x(n, 1.0), y(n);
  std::vector<uint8_t> keep(n);
  for (double p : {0.0, 0.1, 0.5, 0.9}) {
    SCOPED_TRACE(p);
    nn::dropout_forward<double>({y.data(), {n}}, {keep.data(), {n}}, {x.data(), {n}}, p, 11);
    int64_t kept = 0;
    double sum = 0;
    for (int64_t i = 0; i < n; ++i) {
      kept += keep[i];
      sum += y[i];
      ASSERT_EQ(y[i], keep[i] ? 1.0 / (1.0 - p) : 0.0);
    }
    // 5 standard errors of a binomial fraction; inverted scaling keeps the mean at 1.
    EXPECT_NEAR(static_cast<double>(kept) / n, 1.0 - p, 5 * std::sqrt(p * (1 - p) / n) + 1e-12);
    EXPECT_NEAR(sum / n, 1.0, 5 * std::sqrt(p / (1 - p) / n) + 1e-12);
  }
  EXPECT_THROW(nn::dropout_forward<double>({y.data(), {n}}, {keep.data(), {n}}, {x.data(), {n}}, 1.0, 11),
               Error);
  EXPECT_THROW(nn::dropout_forward<double>({y.data(), {n}}, {keep.data(), {n}}, {x.data(), {n}}, -0.1, 11),
               Error);
}

}  // namespace
}  // namespace hoidini::test
