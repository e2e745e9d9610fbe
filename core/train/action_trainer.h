// Training the action classifier (eval/action_classifier.h) on labelled sequences: cross-entropy
// over the classes, AdamW, minibatches of whole sequences each cropped at random (the first and last
// up to `crop` of its frames dropped, as a generated window starts and ends elsewhere than a training
// sequence), features normalised by their mean and std over the training frames. The held-out
// sequences give the file's accuracy and the real embedding statistics of FID.
//
// Randomness: step s draws its batch and crops from (seed, s) alone, so a run is reproducible for a
// fixed thread count.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "data/sequence.h"
#include "eval/action_classifier.h"

namespace hoidini::train {

struct ActionExample {
  std::vector<float> features;  // [frames, kActionFeatures], not normalised
  int64_t frames = 0;
  int64_t label = -1;
};

// A sequence's action features with its label (an index into the classes).
ActionExample action_example(const data::Sequence& s, int64_t label);

struct ActionTrainOptions {
  nn::ActionNetConfig net;  // `in` and `classes` are set from the features and the class names
  int64_t steps = 3000, batch = 32;
  double lr = 1e-3, weight_decay = 1e-2;
  double crop = 0.15;
  uint64_t seed = 1;
  void validate() const;  // throws Error naming the field
};

// (step, the batch's mean loss), every `every` steps and at the last.
using ActionProgress = std::function<void(int64_t step, double loss)>;

eval::ActionClassifier train_action_classifier(const std::vector<ActionExample>& train,
                                               const std::vector<ActionExample>& held_out,
                                               std::vector<std::string> classes,
                                               const ActionTrainOptions& options,
                                               const ActionProgress& progress = {}, int64_t every = 100);

// The share of the examples recognised as their label; their embeddings [n, E] when asked for.
double recognition_accuracy(const eval::ActionClassifier& c, const std::vector<ActionExample>& examples,
                            std::vector<float>* embeddings = nullptr);

}  // namespace hoidini::train
