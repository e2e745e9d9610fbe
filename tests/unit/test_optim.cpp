// AdamW and EMA without PyTorch: the closed-form first step, buffers left alone, checkpointed
// optimiser state that resumes bit-identically, and the EMA's treatment of BatchNorm statistics.
#include <gtest/gtest.h>

#include "support/errors.h"

#include <omp.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "nn/batch_norm.h"
#include "nn/optim.h"
#include "nn/rng.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

using nn::CView;
using nn::ParamStore;
using nn::SafeTensorsFile;
using nn::SafeTensorsWriter;
using nn::Shape;

nn::ParamLayout test_layout() {
  nn::ParamLayout l;
  l.add("enc.weight", {4, 5});
  l.add("enc.bias", {4});
  l.add("bn.running_var", {4}, /*trainable=*/false);
  l.add("head.weight", {3, 2, 2});
  l.add("gain", Shape{});
  return l;
}

template <class T>
void fill(ParamStore<T>& s, nn::Rng& rng, double scale = 1.0) {
  for (size_t i = 0; i < s.layout().entries().size(); ++i)
    for (T& x : s.at(i)) x = static_cast<T>(scale * rng.normal());
}

template <class T>
bool same_bits(const ParamStore<T>& a, const ParamStore<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(T) * a.size()) == 0;
}

// ---- AdamW ------------------------------------------------------------------------------------

// After one step the bias-corrected moments are g and g^2, so p1 = p0 (1 - lr wd) - lr g / (|g| + eps).
template <class T>
void first_step_case(double tol) {
  const nn::AdamWConfig cfg{0.01, 0.9, 0.999, 1e-8, 0.1};
  nn::Rng rng(1);
  ParamStore<T> p(test_layout()), g(test_layout());
  fill(p, rng);
  fill(g, rng);
  g.get("enc.weight")[0] = T(0);  // no gradient: only the decay acts
  const ParamStore<T> p0 = p;
  nn::AdamW<T> opt(test_layout(), cfg);
  opt.step(p, g);
  EXPECT_EQ(opt.steps(), 1);
  const auto& entries = p.layout().entries();
  for (size_t i = 0; i < entries.size(); ++i) {
    for (int64_t k = 0; k < p.at(i).numel(); ++k) {
      const double x0 = p0.at(i)[k], gk = g.at(i)[k];
      const double want = entries[i].trainable
                              ? x0 * (1 - cfg.lr * cfg.weight_decay) - cfg.lr * gk / (std::abs(gk) + cfg.eps)
                              : x0;
      EXPECT_NEAR(p.at(i)[k], want, tol) << entries[i].name << "[" << k << "]";
    }
  }
  // Buffers are bit-identical and their moments stay zero.
  EXPECT_EQ(std::memcmp(p.get("bn.running_var").data, p0.get("bn.running_var").data, 4 * sizeof(T)), 0);
  for (T m : opt.exp_avg().get("bn.running_var")) EXPECT_EQ(m, T(0));
  for (T v : opt.exp_avg_sq().get("bn.running_var")) EXPECT_EQ(v, T(0));
}

TEST(AdamW, FirstStepClosedFormFloat) {
  first_step_case<float>(1e-6);
}
TEST(AdamW, FirstStepClosedFormDouble) {
  first_step_case<double>(1e-14);
}

TEST(AdamW, RejectsBadConfigAndLayouts) {
  EXPECT_THROW(nn::AdamW<float>(test_layout(), {1e-3, 1.0, 0.999, 1e-8, 0.0}), Error);
  EXPECT_THROW(nn::AdamW<float>(test_layout(), {-1e-3, 0.9, 0.999, 1e-8, 0.0}), Error);
  nn::AdamW<float> opt(test_layout());
  nn::ParamLayout other;
  other.add("enc.weight", {4, 5});
  ParamStore<float> p(other), g(other);
  EXPECT_THROW(opt.step(p, g), Error);
  EXPECT_EQ(opt.steps(), 0);
}

// Gradients of step k, the same in every run.
template <class T>
ParamStore<T> grads_of_step(int k) {
  ParamStore<T> g(test_layout());
  nn::Rng rng(1000 + k);
  fill(g, rng);
  return g;
}

// Writes parameters in their own dtype (add_params stores F32, which would round doubles).
template <class T>
void add_exact(SafeTensorsWriter& w, const ParamStore<T>& s) {
  for (size_t i = 0; i < s.layout().entries().size(); ++i) w.add<T>(s.layout().entries()[i].name, s.at(i));
}

// N steps in one go == k steps, checkpoint to disk, restore into a fresh optimiser, N - k steps.
template <class T>
void resume_case(const std::string& tag) {
  const nn::AdamWConfig cfg{3e-3, 0.8, 0.95, 1e-6, 0.05};
  const int n = 7, k = 3;
  nn::Rng rng(2);
  ParamStore<T> start(test_layout());
  fill(start, rng);

  ParamStore<T> a = start;
  nn::AdamW<T> opt_a(test_layout(), cfg);
  for (int s = 1; s <= n; ++s) opt_a.step(a, grads_of_step<T>(s));

  ParamStore<T> b = start;
  const std::string path = work_dir("optim") + "/resume_" + tag + ".safetensors";
  {
    nn::AdamW<T> opt_b(test_layout(), cfg);
    for (int s = 1; s <= k; ++s) opt_b.step(b, grads_of_step<T>(s));
    SafeTensorsWriter w;
    add_exact(w, b);
    opt_b.save_state(w);
    w.write(path);
  }
  const SafeTensorsFile f = SafeTensorsFile::read(path);
  EXPECT_EQ(f.get("adam.step").dtype, nn::DType::I64);
  EXPECT_EQ(f.get("adam.m.enc.weight").dtype, SafeTensorsWriter::default_dtype<T>());
  EXPECT_EQ(f.find("adam.m.bn.running_var"), nullptr);  // buffers have no optimiser state
  ParamStore<T> c(test_layout());
  nn::load_params(f, c, {"adam."});
  nn::AdamW<T> opt_c(test_layout(), cfg);
  opt_c.load_state(f);
  EXPECT_EQ(opt_c.steps(), k);
  for (int s = k + 1; s <= n; ++s) opt_c.step(c, grads_of_step<T>(s));

  EXPECT_EQ(opt_c.steps(), n);
  EXPECT_TRUE(same_bits(c, a));
  EXPECT_TRUE(same_bits(opt_c.exp_avg(), opt_a.exp_avg()));
  EXPECT_TRUE(same_bits(opt_c.exp_avg_sq(), opt_a.exp_avg_sq()));
  // Without the state (a fresh optimiser at step 0) the same resume lands elsewhere.
  ParamStore<T> d(test_layout());
  nn::load_params(f, d, {"adam."});
  nn::AdamW<T> opt_d(test_layout(), cfg);
  for (int s = k + 1; s <= n; ++s) opt_d.step(d, grads_of_step<T>(s));
  EXPECT_FALSE(same_bits(d, a));
}

TEST(AdamW, ResumeFromSavedStateIsBitIdenticalFloat) {
  resume_case<float>("float");
}
TEST(AdamW, ResumeFromSavedStateIsBitIdenticalDouble) {
  resume_case<double>("double");
}

TEST(AdamW, LoadStateErrorsNameTheTensor) {
  nn::AdamW<float> src(test_layout());
  ParamStore<float> p(test_layout());
  nn::Rng rng(3);
  fill(p, rng);
  src.step(p, grads_of_step<float>(1));
  src.step(p, grads_of_step<float>(2));

  // A state file built by `edit` from the valid one; returns the load error ("" if it loads).
  auto load = [&](const std::function<void(SafeTensorsWriter&)>& edit, nn::AdamW<float>& dst) {
    SafeTensorsWriter w;
    edit(w);
    return error_of([&] { dst.load_state(SafeTensorsFile::parse(w.serialize(), "state")); });
  };
  auto all_but = [&](SafeTensorsWriter& w, const std::string& skip) {
    SafeTensorsWriter full;
    src.save_state(full);
    const SafeTensorsFile f = SafeTensorsFile::parse(full.serialize());
    for (const auto& r : f.tensors())
      if (r.name == skip) {
        continue;
      } else if (r.dtype == nn::DType::I64) {
        w.add<int64_t>(r.name, CView<int64_t>(f.values<int64_t>(r.name).data(), Shape{}));
      } else {
        const auto v = f.values<float>(r.name);
        w.add_raw(r.name, r.dtype, r.shape, v.data(), v.size() * sizeof(float));
      }
  };

  nn::AdamW<float> dst(test_layout());
  EXPECT_EQ(load([&](SafeTensorsWriter& w) { all_but(w, ""); }, dst), "");
  EXPECT_EQ(dst.steps(), 2);
  EXPECT_TRUE(same_bits(dst.exp_avg(), src.exp_avg()));

  nn::AdamW<float> fresh(test_layout());
  std::string e = load([&](SafeTensorsWriter& w) { all_but(w, "adam.v.head.weight"); }, fresh);
  EXPECT_TRUE(contains(e, "'adam.v.head.weight'")) << e;
  e = load([&](SafeTensorsWriter& w) { all_but(w, "adam.step"); }, fresh);
  EXPECT_TRUE(contains(e, "'adam.step'")) << e;
  e = load(
      [&](SafeTensorsWriter& w) {
        all_but(w, "adam.m.enc.bias");
        const float wrong[5] = {};
        w.add<float>("adam.m.enc.bias", CView<float>(wrong, {5}));
      },
      fresh);
  EXPECT_TRUE(contains(e, "'adam.m.enc.bias'") && contains(e, "[5]")) << e;
  e = load(
      [&](SafeTensorsWriter& w) {
        all_but(w, "");
        const float x = 0;
        w.add<float>("adam.m.other.weight", CView<float>(&x, {1}));
      },
      fresh);
  EXPECT_TRUE(contains(e, "'adam.m.other.weight'")) << e;
  // A failed load leaves the optimiser as it was.
  EXPECT_EQ(fresh.steps(), 0);
  for (int64_t i = 0; i < fresh.exp_avg().size(); ++i) ASSERT_EQ(fresh.exp_avg().data()[i], 0.f);

  // Another prefix, for a checkpoint that holds several optimisers.
  SafeTensorsWriter w;
  src.save_state(w, "opt.decoder.");
  nn::AdamW<float> other(test_layout());
  other.load_state(SafeTensorsFile::parse(w.serialize()), "opt.decoder.");
  EXPECT_EQ(other.steps(), 2);
  EXPECT_TRUE(same_bits(other.exp_avg_sq(), src.exp_avg_sq()));
}

// Above the size where the loops go parallel: the same bits with one thread or two, buffers intact.
TEST(AdamW, LargeStoreIsIndependentOfThreadCount) {
  nn::ParamLayout l;
  l.add("a", {300, 200});
  l.add("bn.running_var", {1000}, /*trainable=*/false);
  l.add("b", {50001});
  nn::Rng rng(7);
  ParamStore<float> start(l), g(l);
  fill(start, rng);
  fill(g, rng);
  const int saved = omp_get_max_threads();
  std::vector<ParamStore<float>> results;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    ParamStore<float> p = start;
    nn::AdamW<float> opt(l);
    nn::Ema<float> ema(start, 0.99);
    for (int s = 0; s < 3; ++s) {
      opt.step(p, g);
      ema.update(p);
    }
    EXPECT_EQ(std::memcmp(p.get("bn.running_var").data, start.get("bn.running_var").data, 4000), 0);
    results.push_back(p);
    results.push_back(ema.params());
  }
  omp_set_num_threads(saved);
  EXPECT_TRUE(same_bits(results[0], results[2]));
  EXPECT_TRUE(same_bits(results[1], results[3]));
  EXPECT_FALSE(same_bits(results[0], start));
}

// ---- EMA ----------------------------------------------------------------------------------------

TEST(Ema, AveragesTrainableEntriesAndCopiesBuffers) {
  nn::Rng rng(4);
  ParamStore<double> p0(test_layout()), p1(test_layout());
  fill(p0, rng);
  fill(p1, rng);
  nn::Ema<double> ema(p0, 0.9);
  EXPECT_TRUE(same_bits(ema.params(), p0));
  ema.update(p1);
  const auto& entries = p0.layout().entries();
  for (size_t i = 0; i < entries.size(); ++i)
    for (int64_t k = 0; k < p0.at(i).numel(); ++k) {
      const double want = entries[i].trainable ? 0.9 * p0.at(i)[k] + 0.1 * p1.at(i)[k] : p1.at(i)[k];
      EXPECT_NEAR(ema.params().at(i)[k], want, 1e-15) << entries[i].name;
    }
  EXPECT_EQ(std::memcmp(ema.params().get("bn.running_var").data, p1.get("bn.running_var").data, 4 * 8), 0);

  // With the model held fixed at p1, ema = p1 + beta^k (ema_1 - p1).
  const ParamStore<double> e1 = ema.params();
  for (int k = 1; k <= 20; ++k) ema.update(p1);
  for (size_t i = 0; i < entries.size(); ++i)
    for (int64_t k = 0; k < p0.at(i).numel(); ++k) {
      const double want = p1.at(i)[k] + std::pow(0.9, 20) * (e1.at(i)[k] - p1.at(i)[k]);
      EXPECT_NEAR(ema.params().at(i)[k], want, 1e-13) << entries[i].name;
    }
}

TEST(Ema, ExtremeBetas) {
  nn::Rng rng(5);
  ParamStore<float> p0(test_layout()), p1(test_layout());
  fill(p0, rng);
  fill(p1, rng);
  nn::Ema<float> frozen(p0, 1.0), follow(p0, 0.0);
  frozen.update(p1);
  follow.update(p1);
  EXPECT_EQ(frozen.params().get("enc.weight")[7], p0.get("enc.weight")[7]);
  EXPECT_EQ(frozen.params().get("bn.running_var")[2], p1.get("bn.running_var")[2]);
  EXPECT_TRUE(same_bits(follow.params(), p1));
  EXPECT_THROW(nn::Ema<float>(p0, 1.5), Error);
  nn::ParamLayout other;
  other.add("x", {1});
  EXPECT_THROW(frozen.update(ParamStore<float>(other)), Error);
}

// The EMA model's BatchNorm must normalise with the live model's statistics, not the initial 0/1.
TEST(Ema, BatchNormStatisticsFollowTheModel) {
  auto bind = [](const nn::Binder<float>& b) { return nn::bind_batch_norm(b.scope("bn"), 3); };
  nn::ParamLayout layout;
  bind(nn::Binder<float>(&layout));
  ParamStore<float> live(layout);
  const nn::BatchNormW<float> w = bind(nn::Binder<float>(&live));
  for (float& x : w.weight) x = 1.f;
  for (float& x : w.running_var) x = 1.f;
  nn::Ema<float> ema(live, 0.999);

  nn::Rng rng(6);
  std::vector<float> x(8 * 3), y(8 * 3), mean(3), rstd(3);
  for (int step = 0; step < 10; ++step) {
    for (float& v : x) v = static_cast<float>(5.0 + 2.0 * rng.normal());
    nn::batch_norm_forward<float>({y.data(), {8, 3}}, {mean.data(), {3}}, {rstd.data(), {3}},
                                  {x.data(), {8, 3}}, w, /*training=*/true);
    ema.update(live);
  }
  const auto em = ema.params().get("bn.running_mean"), ev = ema.params().get("bn.running_var");
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(em[c], w.running_mean[c]);
    EXPECT_EQ(ev[c], w.running_var[c]);
    EXPECT_GT(em[c], 2.f);  // moved well away from the initial 0 towards the data mean of 5
  }
}

}  // namespace
}  // namespace hoidini::test
