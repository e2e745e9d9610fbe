// AdamW and an exponential moving average of the parameters, as flat loops over ParamStores.
//
// AdamW follows torch.optim.AdamW (amsgrad off) operation by operation, in the same order:
//   p *= 1 - lr * wd;  m = b1 m + (1 - b1) g;  v = b2 v + (1 - b2) g^2;
//   p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps).
// Non-trainable entries (BatchNorm running statistics) are never touched. The update is elementwise,
// so it is deterministic whatever the thread count.
//
// The EMA averages the trainable entries and copies the non-trainable ones from the live model on
// every update: averaging buffers is meaningless, and never updating them (as the reference does)
// leaves the EMA model's BatchNorm statistics at their initial 0/1.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "nn/param_store.h"
#include "nn/safetensors.h"

namespace hoidini::nn {

struct AdamWConfig {
  double lr = 1e-3;
  double beta1 = 0.9, beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 1e-2;
};

template <class T>
class AdamW {
 public:
  AdamW(const ParamLayout& layout, const AdamWConfig& config = {});

  // One update of params from grads (both of the optimiser's layout); advances the step counter.
  void step(ParamStore<T>& params, const GradStore<T>& grads);

  int64_t steps() const { return step_; }
  const AdamWConfig& config() const { return config_; }
  void set_lr(double lr) { config_.lr = lr; }  // for schedules; takes effect at the next step
  const ParamStore<T>& exp_avg() const { return m_; }
  const ParamStore<T>& exp_avg_sq() const { return v_; }

  // The state as "<prefix>m.<param>", "<prefix>v.<param>" (trainable entries, stored in T's own dtype
  // so a resumed run is bit-identical) and "<prefix>step" (I64 scalar). Hyper-parameters are not
  // state: the caller constructs the optimiser with its config before loading.
  void save_state(SafeTensorsWriter& w, const std::string& prefix = "adam.") const;
  void load_state(const SafeTensorsFile& f, const std::string& prefix = "adam.");

 private:
  AdamWConfig config_;
  ParamStore<T> m_, v_;
  std::vector<std::pair<int64_t, int64_t>> ranges_;  // [offset, offset + numel) of trainable entries
  int64_t step_ = 0;
};

template <class T>
class Ema {
 public:
  // Starts as a copy of params.
  Ema(const ParamStore<T>& params, double beta);

  // ema = beta * ema + (1 - beta) * params on trainable entries; non-trainable entries copied.
  void update(const ParamStore<T>& params);

  double beta() const { return beta_; }
  const ParamStore<T>& params() const { return ema_; }
  ParamStore<T>& params() { return ema_; }

 private:
  double beta_;
  ParamStore<T> ema_;
};

}  // namespace hoidini::nn
