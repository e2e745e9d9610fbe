#include "train/presets.h"

#include "nn/check.h"

namespace hoidini::train {

namespace {

Preset tiny() {
  Preset p;
  nn::CphoiConfig& c = p.model;
  c.latent_dim = 32;
  c.layers = 2;
  c.heads = 2;
  c.ff = 64;
  c.context_len = 5;
  c.pred_len = 20;
  c.n_points = 64;
  c.pointnet.out_dim = 16;
  c.pointnet.sa1 = {16, 16};
  c.pointnet.sa2 = {16, 32};
  c.pointnet.sa3 = {32, 64};
  c.pointnet.fp3 = {32};
  c.pointnet.fp2 = {32};
  c.pointnet.fp1 = {16};
  c.compact_text.dim = 16;
  c.compact_text.layers = 1;
  c.compact_text.heads = 2;
  c.compact_text.ff = 32;
  c.compact_text.max_len = 16;
  p.train.batch = 8;
  p.train.lr = 1e-3;    // a small network learns in a few hundred steps
  p.train.ema = 0.999;  // a short run: the average must follow within a few hundred steps
  p.train.val_windows = 16;
  p.steps = 300;
  p.val_every = 50;
  p.checkpoint_every = 100;
  return p;
}

Preset embedded() {
  Preset p;
  nn::CphoiConfig& c = p.model;
  c.latent_dim = 256;
  c.layers = 4;
  c.heads = 4;
  c.ff = 512;
  c.n_points = 256;
  c.pointnet.out_dim = 128;
  c.pointnet.sa1 = {32, 32, 64};
  c.pointnet.sa2 = {64, 64, 128};
  c.pointnet.sa3 = {128, 128, 256};
  c.pointnet.fp3 = {128, 128};
  c.pointnet.fp2 = {128, 64};
  c.pointnet.fp1 = {64, 64};
  c.compact_text.dim = 128;
  c.compact_text.layers = 2;
  c.compact_text.heads = 4;
  c.compact_text.ff = 256;
  c.compact_text.max_len = 32;
  p.train.batch = 32;
  // A few thousand steps, not the paper's hundreds of thousands: a larger step, and an average that
  // forgets the initial weights within the run (0.9999 would still be 55 % initial after 6000 steps).
  p.train.lr = 2e-4;
  p.train.ema = 0.999;
  p.steps = 6000;  // about 2-3 h at the measured 1.3-2 s per step (docs/training.md)
  p.val_every = 500;
  p.checkpoint_every = 500;
  return p;
}

}  // namespace

const std::vector<std::string>& preset_names() {
  static const std::vector<std::string> names = {"tiny", "embedded"};
  return names;
}

Preset training_preset(const std::string& name) {
  if (name == "tiny") return tiny();
  if (name == "embedded") return embedded();
  HOI_FAIL("unknown training preset '", name, "' (expected tiny or embedded)");
}

}  // namespace hoidini::train
