// The trainer on the tiny preset and a tiny dataset of hand-made motions: the loss falls, a resumed
// run is bit-identical to an uninterrupted one, the model file it writes loads, and a checkpoint
// refuses data it was not trained on.
#include <gtest/gtest.h>
#include <omp.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "diffusion/schedule.h"
#include "nn/model_file.h"
#include "object_library.h"
#include "repr/normalizer.h"
#include "support/errors.h"
#include "support/train_fixture.h"
#include "support/twin.h"
#include "train/presets.h"
#include "train/trainer.h"
#include "support/assets.h"

namespace hoidini::test {
namespace {

std::string dataset(const std::string& name, uint64_t seed = 1) {
  const std::string dir = work_dir("trainer") + "/" + name;
  make_train_dataset(dir, 6, 2, 60, seed);
  return dir;
}

train::TrainingData load(const std::string& dir) {
  return train::TrainingData::load(dir, [](const std::string& name) { return library_mesh_file(name); });
}

// The tiny preset with a smaller normaliser fit (the statistics are not what these tests check).
train::Preset tiny() {
  train::Preset p = train::training_preset("tiny");
  p.train.normalizer_windows = 64;
  return p;
}

template <class T>
bool same_bits(const nn::ParamStore<T>& a, const nn::ParamStore<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(T) * a.size()) == 0;
}

double mean(const std::vector<double>& v, size_t first, size_t n) {
  double s = 0;
  for (size_t i = first; i < first + n; ++i) s += v[i];
  return s / static_cast<double>(n);
}

TEST(Trainer, TrainingAndValidationLossesFall) {
  // One thread: the tiny network's kernels are too small for a second one to pay off, and on a busy
  // (CI) machine every OpenMP barrier can wait for a descheduled thread (7x slower measured).
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const train::Preset p = tiny();
  auto tr = train::Trainer::create(load(dataset("falls")), p.model, p.train);
  ASSERT_TRUE(tr->has_validation());
  const double baseline = tr->baseline();
  ASSERT_GT(baseline, 0);
  const train::Validation before = tr->validate();
  std::vector<double> losses;
  for (int i = 0; i < 300; ++i) losses.push_back(tr->step());
  const train::Validation after = tr->validate();
  const double first = mean(losses, 0, 10), last = mean(losses, losses.size() - 20, 20);
  std::printf("train loss %.4f -> %.4f, val %.4f -> %.4f (EMA %.4f), baseline %.4f, %.1f s\n", first, last,
              before.live, after.live, after.ema, baseline, tr->seconds());
  EXPECT_LT(last, 0.6 * first);
  EXPECT_LT(after.live, 0.7 * before.live);
  EXPECT_LT(after.ema, before.ema);  // the EMA follows (beta 0.999 over 300 steps)
  omp_set_num_threads(threads);
}

TEST(Trainer, ResumeIsBitIdenticalToAnUninterruptedRun) {
  const train::Preset p = tiny();
  const std::string dir = dataset("resume");
  const std::string ckpt = work_dir("trainer") + "/resume.ckpt.safetensors";
  auto whole = train::Trainer::create(load(dir), p.model, p.train);
  std::vector<double> a, b;
  for (int i = 0; i < 12; ++i) a.push_back(whole->step());
  {
    auto first = train::Trainer::create(load(dir), p.model, p.train);
    for (int i = 0; i < 5; ++i) b.push_back(first->step());
    first->validate();
    first->save_checkpoint(ckpt);
  }
  auto resumed = train::Trainer::resume(ckpt, load(dir));
  EXPECT_EQ(resumed->steps_done(), 5);
  for (int i = 0; i < 7; ++i) b.push_back(resumed->step());
  EXPECT_EQ(a, b);
  EXPECT_TRUE(same_bits(whole->params(), resumed->params()));  // BatchNorm running statistics included
  EXPECT_TRUE(same_bits(whole->ema_params(), resumed->ema_params()));
  EXPECT_EQ(whole->normalizer().mean(), resumed->normalizer().mean());
  EXPECT_EQ(whole->normalizer().stddev(), resumed->normalizer().stddev());
  const train::Validation va = whole->validate(), vb = resumed->validate();
  EXPECT_EQ(va.live, vb.live);
  EXPECT_EQ(va.ema, vb.ema);
  // The training really moved the weights (so the comparison above could fail).
  auto fresh = train::Trainer::create(load(dir), p.model, p.train);
  EXPECT_FALSE(same_bits(fresh->params(), resumed->params()));
}

TEST(Trainer, CheckpointRefusesOtherDataAndBrokenFiles) {
  const train::Preset p = tiny();
  const std::string ckpt = work_dir("trainer") + "/refuse.ckpt.safetensors";
  auto tr = train::Trainer::create(load(dataset("refuse_a")), p.model, p.train);
  tr->step();
  tr->save_checkpoint(ckpt);
  const std::string other = dataset("refuse_b", 2);
  EXPECT_TRUE(contains(error_of([&] { train::Trainer::resume(ckpt, load(other)); }), "fingerprint"));
  const std::string model = work_dir("trainer") + "/refuse.model.safetensors";
  tr->write_model(model);
  EXPECT_TRUE(
      contains(error_of([&] { train::Trainer::resume(model, load(other)); }), "not a training checkpoint"));
}

TEST(Trainer, FineTuneStartsFromTheModelAndKeepsItsLineage) {
  const train::Preset p = tiny();
  const std::string model = work_dir("trainer") + "/tune_base.model.safetensors";
  auto base = train::Trainer::create(load(dataset("tune_a")), p.model, p.train);
  for (int i = 0; i < 8; ++i) base->step();
  base->validate();
  base->write_model(model);
  // Its recorded options with seed + 1 (new batches), unless overridden.
  const std::string other = dataset("tune_b", 2);
  train::TrainOptions o = p.train;
  o.seed += 1;
  EXPECT_EQ(train::Trainer::fine_tune(model, load(other))->options().to_json(), o.to_json());
  o.seed = 7;
  o.lr = 3e-5;
  auto tuned = train::Trainer::fine_tune(model, load(other), {std::nullopt, 7, 3e-5});
  EXPECT_EQ(tuned->options().to_json(), o.to_json());

  // On other data: the model's weights (live and EMA), normaliser and vocabulary, step 0.
  EXPECT_EQ(tuned->steps_done(), 0);
  EXPECT_EQ(tuned->prior_steps(), 8);
  EXPECT_TRUE(same_bits(tuned->params(), base->ema_params()));
  EXPECT_TRUE(same_bits(tuned->ema_params(), base->ema_params()));
  EXPECT_EQ(tuned->normalizer().mean(), base->normalizer().mean());
  EXPECT_EQ(tuned->model_config().to_json(), base->model_config().to_json());
  // Its validation is the model's score on the same windows.
  EXPECT_EQ(tuned->validate().live, train::Trainer::score_model(model, load(other), o).loss);

  for (int i = 0; i < 3; ++i) tuned->step();
  EXPECT_FALSE(same_bits(tuned->params(), base->ema_params()));
  // The lineage survives a checkpoint and reaches the model file.
  const std::string ckpt = work_dir("trainer") + "/tune.ckpt.safetensors";
  tuned->save_checkpoint(ckpt);
  auto resumed = train::Trainer::resume(ckpt, load(other));
  EXPECT_EQ(resumed->prior_steps(), 8);
  resumed->step();
  const std::string out = work_dir("trainer") + "/tune.model.safetensors";
  resumed->write_model(out);
  const nn::ModelFile m = nn::read_model(out);
  EXPECT_EQ(m.metadata.at("trained_steps"), "12");
  EXPECT_EQ(m.metadata.at("init_trained_steps"), "8");
  EXPECT_EQ(m.metadata.at("init_model"), "tune_base.model.safetensors");
  EXPECT_EQ(m.metadata.at("data_fingerprint"), load(other).fingerprint());
}

TEST(Trainer, FineTuneRefitsTheFeaturesTheModelNeverSawVary) {
  const train::Preset p = tiny();
  const std::string model = work_dir("trainer") + "/refit_base.model.safetensors";
  auto base = train::Trainer::create(load(dataset("refit_a")), p.model, p.train);  // straight legs
  for (int i = 0; i < 2; ++i) base->step();
  base->write_model(model);
  const std::string bent = work_dir("trainer") + "/refit_b";
  make_train_dataset(bent, 6, 2, 60, 1, 0.6);  // the same motions on bending knees
  auto plain = train::Trainer::fine_tune(model, load(bent));
  auto refit = train::Trainer::fine_tune(model, load(bent), {.refit_unseen = true});
  EXPECT_EQ(plain->refit_features(), 0);
  EXPECT_EQ(plain->normalizer().stddev(), base->normalizer().stddev());

  // Exactly the features frozen before and varying now changed, to this data's statistics.
  const repr::Normalizer& was = base->normalizer();
  const repr::Normalizer& now = refit->normalizer();
  const nn::CView<float> w = refit->params().get("input_process.poseEmbedding.weight");
  const nn::CView<float> w_ema = refit->ema_params().get("input_process.poseEmbedding.weight");
  int64_t changed = 0;
  for (int64_t j = 0; j < int64_t(was.stddev().size()); ++j) {
    if (now.stddev()[j] == was.stddev()[j] && now.mean()[j] == was.mean()[j]) continue;
    ++changed;
    EXPECT_TRUE(repr::frozen_std(was.stddev()[j])) << "feature " << j << " was not frozen";
    EXPECT_FALSE(repr::frozen_std(now.stddev()[j])) << "feature " << j;
    for (int64_t r = 0; r < w.shape[0]; ++r) {
      ASSERT_EQ(w.data[r * w.shape[1] + j], 0.f) << "the input weights of feature " << j << " start at zero";
      ASSERT_EQ(w_ema.data[r * w.shape[1] + j], 0.f);
    }
  }
  EXPECT_GE(changed, 4) << "each knee's 6D rotation: the two values a hinge about x moves";
  EXPECT_EQ(changed, refit->refit_features());
  // The frozen std scaled the knees' rotation to ~1e4 in normalised units (the loss 3e6 against 1.2
  // on the model's own data); refit, what is left (10) is the feet's positions, which moved before
  // and now move far more: the fine-tune's to learn.
  const double own = base->validate().live, before = plain->validate().live;
  EXPECT_GT(before, 1000 * own);
  EXPECT_LT(refit->validate().live, 1e-3 * before);
  // The count survives a checkpoint and reaches the model file's provenance.
  refit->step();
  const std::string ckpt = work_dir("trainer") + "/refit.ckpt.safetensors";
  refit->save_checkpoint(ckpt);
  auto resumed = train::Trainer::resume(ckpt, load(bent));
  EXPECT_EQ(resumed->refit_features(), changed);
  EXPECT_EQ(resumed->normalizer().stddev(), now.stddev());
  const std::string out = work_dir("trainer") + "/refit.model.safetensors";
  resumed->write_model(out);
  EXPECT_EQ(nn::read_model(out).metadata.at("init_refit_features"), std::to_string(changed));
}

TEST(Trainer, RunWritesLogCheckpointAndALoadableModel) {
  train::Preset p = tiny();
  p.train.val_windows = 4;
  const std::string dir = dataset("run"), out = work_dir("trainer") + "/run";
  std::filesystem::create_directories(out);
  train::RunOptions ro;
  ro.steps = 6;
  ro.val_every = 3;
  ro.checkpoint_every = 4;
  ro.checkpoint = out + "/checkpoint.safetensors";
  ro.log = out + "/log.csv";
  ro.model = out + "/model.safetensors";
  int calls = 0;
  ro.on_step = [&](const train::Progress& pr) {
    ++calls;
    EXPECT_EQ(pr.step, calls);
    EXPECT_EQ(pr.total, 6);
  };
  for (const std::string& f : {ro.log, ro.model}) std::filesystem::remove(f);
  // Stopped after step 4 (as Ctrl-C does): a checkpoint, no model.
  train::RunOptions first = ro;
  first.should_stop = [&] { return calls == 3; };  // checked before on_step counts the step
  auto tr = train::Trainer::create(load(dir), p.model, p.train);
  EXPECT_FALSE(train::run_training(*tr, first));
  EXPECT_FALSE(std::filesystem::exists(ro.model));
  // Resumed from that checkpoint, as `hoidini train --resume` does.
  auto resumed = train::Trainer::resume(ro.checkpoint, load(dir));
  ASSERT_EQ(resumed->steps_done(), 4);
  ASSERT_TRUE(train::run_training(*resumed, ro));
  EXPECT_EQ(calls, 6);
  std::ifstream log(ro.log);
  std::string line;
  std::vector<std::string> rows;
  while (std::getline(log, line)) rows.push_back(line);
  ASSERT_EQ(rows.size(), 7u);  // header + steps 1..6, none repeated
  EXPECT_EQ(rows[0], "step,train_loss,val_loss,val_loss_ema,val_baseline,lr,seconds");
  for (int i = 1; i <= 6; ++i) EXPECT_EQ(rows[i].substr(0, 2), std::to_string(i) + ",");
  EXPECT_TRUE(contains(rows[1], ",,,,"));  // no validation at step 1
  EXPECT_FALSE(contains(rows[3], ",,"));   // validation at step 3 (every field filled)
  EXPECT_FALSE(contains(rows[6], ",,"));   // and at the end
  const nn::ModelFile m = nn::read_model(ro.model);
  EXPECT_EQ(m.config.to_json(), resumed->model_config().to_json());
  EXPECT_TRUE(same_bits(m.params, resumed->ema_params()));
  EXPECT_EQ(m.metadata.at("trained_steps"), "6");
  EXPECT_EQ(m.metadata.at("weights"), "ema");
  EXPECT_EQ(m.metadata.at("data_fingerprint"), resumed->data().fingerprint());
  EXPECT_TRUE(m.metadata.count("final_val_loss"));
  const repr::Normalizer norm = repr::Normalizer::read(m.file);
  EXPECT_EQ(norm.mean(), resumed->normalizer().mean());
}

}  // namespace
}  // namespace hoidini::test
