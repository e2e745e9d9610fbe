// `hoidini train-classifier`: trains the action classifier of the realism metrics
// (eval/action_classifier.h, docs/eval.md "Realism") on a dataset's train split, measures it on the
// held-out val and test splits (their accuracy and embedding statistics go into the file) and
// prints a summary as JSON: the sequences, the held-out accuracy per action, diversity,
// multimodality, the data's fingerprint and the seconds taken. --score FILE instead recognises
// every sequence of the dataset (all splits) with a classifier file and prints its accuracy.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "args.h"
#include "commands.h"
#include "data/sequence.h"
#include "data/synth_motion.h"
#include "data_paths.h"
#include "dataset_objects.h"
#include "nn/check.h"
#include "object_library.h"
#include "progress_bar.h"
#include "train/action_trainer.h"
#include "train/training_data.h"

namespace hoidini::cli {

namespace {

struct ClassifierFlags {
  std::string data, out, score;
  train::ActionTrainOptions train;
  api::DataOverrides paths;
};

Args classifier_args(ClassifierFlags& f) {
  Args a(
      "usage: hoidini train-classifier --data DIR --out FILE [options]\n"
      "       hoidini train-classifier --score FILE --data DIR");
  a.option("--data", f.data, "DIR",
           "the dataset (hoidini synthesize): trains on its train split, measures on val + test")
      .option("--out", f.out, "FILE", "the classifier file (safetensors)")
      .option("--steps", f.train.steps, "N", "optimiser steps (default 3000)")
      .option("--batch", f.train.batch, "B", "sequences per step (default 32)")
      .option("--lr", f.train.lr, "X", "AdamW's learning rate (default 1e-3)")
      .option("--seed", f.train.seed, "S",
              "seed of the initialisation, the batches and the crops (default 1)")
      .option("--score", f.score, "FILE", "recognise every sequence of DIR with this classifier instead")
      .option("--data-dir", f.paths.data_dir, "DIR", "the data folder: the objects (default: the install's)");
  return a;
}

// A sequence labelled by its action's index in data::kActions, appended to out.
void add_example(std::vector<train::ActionExample>& out, const data::Sequence& s,
                 const std::vector<std::string>& classes) {
  const auto it = std::find(classes.begin(), classes.end(), s.action);
  HOI_CHECK(it != classes.end(), "sequence ", s.id, " has action '", s.action,
            "', not one of the classifier's classes");
  out.push_back(train::action_example(s, it - classes.begin()));
}

// Each example recognised once: {sequences, accuracy, per_action: {name: {sequences, accuracy}}}.
nlohmann::json recognition_json(const eval::ActionClassifier& c,
                                const std::vector<train::ActionExample>& xs) {
  std::vector<std::array<int64_t, 2>> tally(c.classes().size());  // per class: recognised, seen
  for (const train::ActionExample& e : xs) {
    std::array<int64_t, 2>& t = tally[size_t(e.label)];
    t[0] += c.recognise(e.features.data(), e.frames).action == e.label, ++t[1];
  }
  nlohmann::json per = nlohmann::json::object();
  int64_t right = 0;
  for (size_t k = 0; k < tally.size(); ++k) {
    right += tally[k][0];
    if (tally[k][1] > 0)
      per[c.classes()[k]] = {{"sequences", tally[k][1]},
                             {"accuracy", double(tally[k][0]) / double(tally[k][1])}};
  }
  return {{"sequences", xs.size()},
          {"accuracy", xs.empty() ? 0.0 : double(right) / double(xs.size())},
          {"per_action", per}};
}

void run_score(const ClassifierFlags& f) {
  const eval::ActionClassifier c = eval::ActionClassifier::load(f.score);
  const data::Dataset d = data::Dataset::open(f.data);
  std::vector<train::ActionExample> xs;
  for (const data::DatasetEntry& e : d.entries()) add_example(xs, d.load(e), c.classes());
  nlohmann::json j = {{"classifier", f.score}, {"data", f.data}};
  j.update(recognition_json(c, xs));
  std::printf("%s\n", j.dump(2).c_str());
}

void run(const ClassifierFlags& f) {
  const auto t0 = std::chrono::steady_clock::now();
  const api::ObjectLibrary objects = api::ObjectLibrary::open(api::resolve_data_paths(f.paths).objects);
  // The fingerprint is the CPHOI trainer's (train and val splits, meshes): the same data, the same id.
  const train::TrainingData data = train::TrainingData::load(
      f.data, [&](const std::string& object) { return dataset_object_path(objects, f.data, object); });
  std::vector<std::string> classes;
  for (const data::Action a : data::kActions) classes.push_back(data::action_name(a));
  std::vector<train::ActionExample> train, held_out;
  for (const data::Sequence& s : data.train()) add_example(train, s, classes);
  for (const data::Sequence& s : data.val()) add_example(held_out, s, classes);
  const data::Dataset d = data::Dataset::open(f.data);
  for (const data::DatasetEntry& e : d.split("test")) add_example(held_out, d.load(e), classes);
  std::fprintf(stderr, "data: %zu train and %zu held-out sequences, fingerprint %s\n", train.size(),
               held_out.size(), data.fingerprint().c_str());
  ProgressBar bar("train-classifier", f.train.steps, "step");
  const auto started = std::chrono::steady_clock::now();
  eval::ActionClassifier c = train::train_action_classifier(
      train, held_out, classes, f.train,
      [&](int64_t step, double loss) {
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
        char note[48];
        std::snprintf(note, sizeof note, "loss %.4f", loss);
        bar.update(step, s / double(step), note);
      },
      50);
  bar.finish();
  c.provenance()["data_fingerprint"] = data.fingerprint();
  c.provenance()["body"] = "builtin";
  c.save(f.out);
  const eval::RealEmbeddings& r = c.real();
  const nlohmann::json j = {
      {"out", f.out},
      {"data_fingerprint", data.fingerprint()},
      {"train_sequences", train.size()},
      {"train_accuracy", train::recognition_accuracy(c, train)},
      {"held_out",
       {{"sequences", r.stats.count},
        {"accuracy", r.accuracy},
        {"diversity", r.diversity},
        {"multimodality", r.multimodality},
        {"per_action", recognition_json(c, held_out)["per_action"]}}},
      {"steps", f.train.steps},
      {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}};
  std::printf("%s\n", j.dump(2).c_str());
}

}  // namespace

int train_classifier_command(const Words& words) {
  ClassifierFlags f;
  Args args = classifier_args(f);
  const auto check = [&] {
    if (f.data.empty()) throw UsageError("--data DIR is required");
    if (!f.score.empty() && !f.out.empty()) throw UsageError("--score FILE takes only --data DIR");
    if (f.score.empty() && f.out.empty()) throw UsageError("--out FILE is required (or --score FILE)");
    try {
      f.train.validate();
    } catch (const Error& e) {
      throw UsageError(e.what());
    }
  };
  if (const std::optional<int> code = parse_command(args, words, "train-classifier", check)) return *code;
  try {
    f.score.empty() ? run(f) : run_score(f);
    return 0;
  } catch (const std::exception& e) {
    return failure("train-classifier", e.what(), 1);
  }
}

}  // namespace hoidini::cli
