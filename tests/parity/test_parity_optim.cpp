// Parity of nn::AdamW with torch.optim.AdamW (tests/reference/twin_optim.py), live: the parameters
// after every step of a 5-step run whose learning rate changes mid-way, and the final moments.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "nn/optim.h"
#include "support/compare.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

template <class T>
void expect_close(const nn::SafeTensorsFile& f, const std::string& name, nn::CView<T> ours, double tol) {
  const auto ref = f.values<double>(name);
  ASSERT_EQ(static_cast<int64_t>(ref.size()), ours.numel()) << name;
  const Diff d = diff(ours.data, ref.data(), ours.numel());
  EXPECT_LE(d.rel, tol) << name << ": " << d.str();
  std::printf("  %-32s %s\n", name.c_str(), d.str().c_str());
}

template <class T>
void adamw_case(const std::string& dtype, double tol) {
  const int steps = 5;
  const auto f =
      run_twin("twin_optim.py", {"--dtype", dtype, "--steps", std::to_string(steps)}, "optim_" + dtype);
  // The twin's parameter set; its running statistics are a buffer the optimiser must not touch.
  nn::ParamLayout layout;
  for (const auto& r : f.tensors()) {
    if (r.name.rfind("param.", 0) != 0) continue;
    nn::Shape s;
    for (int64_t d : r.shape) s.dims[s.rank++] = d;
    layout.add(r.name.substr(6), s, r.name.find("running_") == std::string::npos);
  }
  ASSERT_LT(layout.trainable_size(), layout.size());
  nn::ParamStore<T> params(layout);
  nn::load_params(f, params, {}, "param.");
  const nn::ParamStore<T> initial = params;
  auto scalar = [&](const std::string& name) { return f.values<double>(name).at(0); };
  nn::AdamW<T> opt(layout, {scalar("config.lr"), scalar("config.beta1"), scalar("config.beta2"),
                            scalar("config.eps"), scalar("config.weight_decay")});
  nn::GradStore<T> grads(layout);
  const auto& entries = layout.entries();
  for (int k = 1; k <= steps; ++k) {
    const std::string step = std::to_string(k) + ".";
    for (size_t i = 0; i < entries.size(); ++i) {
      if (entries[i].trainable)
        f.copy_to<T>("grad." + step + entries[i].name, grads.at(i));
      else
        for (T& g : grads.at(i)) g = T(1);  // a gradient the optimiser must ignore
    }
    opt.set_lr(scalar("lr." + std::to_string(k)));
    opt.step(params, grads);
    for (size_t i = 0; i < entries.size(); ++i) {
      if (entries[i].trainable) {
        expect_close<T>(f, "after." + step + entries[i].name, params.at(i), tol);
      } else {
        EXPECT_EQ(std::memcmp(params.at(i).data, initial.at(i).data, sizeof(T) * params.at(i).numel()), 0)
            << entries[i].name << " changed";
      }
    }
  }
  EXPECT_EQ(opt.steps(), f.values<int64_t>("state.step").at(0));
  for (size_t i = 0; i < entries.size(); ++i) {
    if (!entries[i].trainable) continue;
    expect_close<T>(f, "state.exp_avg." + entries[i].name, opt.exp_avg().at(i), tol);
    expect_close<T>(f, "state.exp_avg_sq." + entries[i].name, opt.exp_avg_sq().at(i), tol);
  }
}

TEST(ParityOptim, AdamWFloat32) {
  adamw_case<float>("float32", 1e-6);
}
TEST(ParityOptim, AdamWFloat64) {
  adamw_case<double>("float64", 1e-12);
}

}  // namespace
}  // namespace hoidini::test
