// The realism metrics (eval/realism.h) against closed forms, the action features' frame invariance,
// the classifier file's round trip and the trainer on a problem only the segment pooling can solve.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "body/skeleton.h"
#include "eval/action_classifier.h"
#include "eval/action_features.h"
#include "eval/realism.h"
#include "nn/check.h"
#include "nn/rng.h"
#include "nn/safetensors.h"
#include "support/twin.h"
#include "train/action_trainer.h"

namespace hoidini::test {
namespace {

using eval::EmbeddingStats;

EmbeddingStats stats(std::vector<double> mean, std::vector<double> cov) {
  EmbeddingStats s;
  s.mean = std::move(mean), s.covariance = std::move(cov), s.count = 10;
  return s;
}

TEST(Realism, FrechetDistanceOfGaussiansAgainstTheClosedForm) {
  // Diagonal covariances: |dm|^2 + sum (sqrt(a) - sqrt(b))^2.
  const EmbeddingStats a = stats({0, 1, 2}, {4, 0, 0, 0, 1, 0, 0, 0, 9});
  const EmbeddingStats b = stats({1, 1, 0}, {1, 0, 0, 0, 1, 0, 0, 0, 4});
  EXPECT_NEAR(eval::frechet_distance(a, b), 1 + 4 + (1 + 0 + 1), 1e-9);
  EXPECT_NEAR(eval::frechet_distance(a, a), 0, 1e-9);
  // Both turned by one rotation: the distance does not change (a full, non-diagonal case).
  const double c = std::cos(0.7), s = std::sin(0.7);
  const double R[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
  const auto turn = [&](const EmbeddingStats& x) {
    EmbeddingStats y = x;
    for (int i = 0; i < 3; ++i) {
      y.mean[i] = 0;
      for (int k = 0; k < 3; ++k) y.mean[i] += R[3 * i + k] * x.mean[k];
      for (int j = 0; j < 3; ++j) {
        double v = 0;
        for (int k = 0; k < 3; ++k)
          for (int l = 0; l < 3; ++l) v += R[3 * i + k] * x.covariance[3 * k + l] * R[3 * j + l];
        y.covariance[3 * i + j] = v;
      }
    }
    return y;
  };
  EXPECT_NEAR(eval::frechet_distance(turn(a), turn(b)), 7, 1e-9);
  EXPECT_THROW(eval::frechet_distance(a, stats({0, 0}, {1, 0, 0, 1})), Error);
}

TEST(Realism, StatisticsAndPairDistances) {
  // (0,0), (3,4), (0,4): pair distances 5, 4 and 3.
  const std::vector<float> x = {0, 0, 3, 4, 0, 4};
  const EmbeddingStats s = eval::embedding_stats(x, 3, 2);
  EXPECT_NEAR(s.mean[0], 1, 1e-12);
  EXPECT_NEAR(s.mean[1], 8.0 / 3, 1e-6);
  EXPECT_NEAR(s.covariance[0], (1 + 4 + 1) / 2.0, 1e-6);  // unbiased
  EXPECT_NEAR(eval::mean_pair_distance(x, 3, 2), 4, 1e-12);
  // Labels {0, 0, 1}: only label 0 has a pair, at distance 5.
  EXPECT_NEAR(eval::multimodality(x, {0, 0, 1}, 2), 5, 1e-12);
  EXPECT_NEAR(eval::multimodality(x, {0, 1, 2}, 2), 0, 1e-12);
  EXPECT_THROW(eval::embedding_stats(x, 4, 2), Error);
}

// A random motion: joints, rotations and translations of F frames.
struct RandomMotion {
  std::vector<float> joints, rot, trans;
  RandomMotion(int64_t F, nn::Rng& rng) {
    for (int64_t i = 0; i < F * body::kJoints * 3; ++i) joints.push_back(float(rng.normal()));
    for (int64_t f = 0; f < F; ++f) {
      const double a = rng.uniform(-3, 3), c = std::cos(a), s = std::sin(a);
      const float r[9] = {float(c), 0, float(s), 0, 1, 0, float(-s), 0, float(c)};  // about y
      rot.insert(rot.end(), r, r + 9);
      for (int k = 0; k < 3; ++k) trans.push_back(float(rng.normal()));
    }
  }
  // The same motion turned by yaw about z and shifted in the floor plane.
  RandomMotion turned(double yaw, double dx, double dy) const {
    RandomMotion m = *this;
    const double c = std::cos(yaw), s = std::sin(yaw);
    const auto point = [&](const float* p, float* q) {
      q[0] = float(c * p[0] - s * p[1] + dx), q[1] = float(s * p[0] + c * p[1] + dy), q[2] = p[2];
    };
    for (size_t i = 0; i < joints.size(); i += 3) point(&joints[i], &m.joints[i]);
    for (size_t i = 0; i < trans.size(); i += 3) point(&trans[i], &m.trans[i]);
    for (size_t f = 0; f < rot.size(); f += 9)
      for (int col = 0; col < 3; ++col) {
        const float* r = &rot[f];
        m.rot[f + col] = float(c * r[col] - s * r[3 + col]);
        m.rot[f + 3 + col] = float(s * r[col] + c * r[3 + col]);
      }
    return m;
  }
};

TEST(ActionFeatures, ReadTheSameInAnyFloorFrameAndHoldTheObjectsVelocity) {
  nn::Rng rng(3);
  const int64_t F = 6;
  const RandomMotion m(F, rng), t = m.turned(2.1, 0.7, -1.3);
  const std::vector<float> a = eval::action_features(m.joints.data(), m.rot.data(), m.trans.data(), F, 20);
  const std::vector<float> b = eval::action_features(t.joints.data(), t.rot.data(), t.trans.data(), F, 20);
  ASSERT_EQ(int64_t(a.size()), F * eval::kActionFeatures);
  for (size_t i = 0; i < a.size(); ++i)
    ASSERT_NEAR(a[i], b[i], 2e-5) << "feature " << i % eval::kActionFeatures;
  // The object's vertical velocity (feature 174 + 2) at frame 2: the central difference at 20 fps.
  const int64_t D = eval::kActionFeatures;
  EXPECT_NEAR(a[2 * D + 176], (m.trans[3 * 3 + 2] - m.trans[1 * 3 + 2]) * 20 / 2, 1e-4);
  // Its height (feature 156 + 2) is the world's.
  EXPECT_NEAR(a[2 * D + 158], m.trans[2 * 3 + 2], 1e-6);
  EXPECT_THROW(eval::action_features(m.joints.data(), m.rot.data(), m.trans.data(), 1, 20), Error);
}

// Three classes told apart only by the order of the frames: feature 0 rises, falls, or rises and
// falls (with noise), so its mean over all frames is the same in every class; the others are 0.
std::vector<train::ActionExample> ordered_examples(int n, uint64_t seed) {
  nn::Rng rng(seed);
  std::vector<train::ActionExample> xs;
  for (int i = 0; i < n; ++i) {
    train::ActionExample e;
    e.label = i % 3;
    e.frames = 24 + rng.uniform_int(12);
    e.features.assign(e.frames * eval::kActionFeatures, 0.f);
    for (int64_t f = 0; f < e.frames; ++f) {
      const double u = double(f) / double(e.frames - 1);
      const double v = e.label == 0 ? u : e.label == 1 ? 1 - u : 1 - std::abs(2 * u - 1);
      e.features[f * eval::kActionFeatures] = float(3 * v + 0.3 * rng.normal());
    }
    xs.push_back(std::move(e));
  }
  return xs;
}

TEST(ActionTrainer, LearnsWhatOnlyTheOrderOfTheFramesTells) {
  const auto train_set = ordered_examples(60, 1), held_out = ordered_examples(30, 2);
  train::ActionTrainOptions o;
  o.net.hidden = 16, o.net.embed = 8;
  o.steps = 300, o.batch = 16, o.lr = 3e-3;
  std::vector<double> losses;
  const eval::ActionClassifier c = train::train_action_classifier(
      train_set, held_out, {"rise", "fall", "peak"}, o, [&](int64_t, double l) { losses.push_back(l); }, 50);
  ASSERT_EQ(losses.size(), 6u);
  EXPECT_LT(losses.back(), 0.5 * losses.front());
  EXPECT_GE(c.real().accuracy, 0.95);
  EXPECT_EQ(c.real().stats.count, 30);
  EXPECT_GT(c.real().diversity, c.real().multimodality);  // the classes lie apart in the embedding
  // One step has not learnt it: the test can fail.
  o.steps = 1;
  EXPECT_LT(train::train_action_classifier(train_set, held_out, {"rise", "fall", "peak"}, o).real().accuracy,
            0.8);
}

TEST(ActionClassifier, FileRoundTripRecognisesAlike) {
  const auto xs = ordered_examples(12, 5);
  train::ActionTrainOptions o;
  o.net.hidden = 8, o.net.embed = 4, o.steps = 20, o.batch = 4;
  const eval::ActionClassifier c = train::train_action_classifier(xs, xs, {"rise", "fall", "peak"}, o);
  const std::string path = work_dir("action_classifier") + "/c.safetensors";
  c.save(path);
  const eval::ActionClassifier d = eval::ActionClassifier::load(path);
  EXPECT_EQ(d.classes(), c.classes());
  EXPECT_EQ(d.provenance().at("steps"), "20");
  EXPECT_EQ(d.real().stats.count, 12);
  EXPECT_EQ(d.real().stats.covariance, c.real().stats.covariance);
  EXPECT_DOUBLE_EQ(d.real().accuracy, c.real().accuracy);
  const auto a = c.recognise(xs[4].features.data(), xs[4].frames),
             b = d.recognise(xs[4].features.data(), xs[4].frames);
  EXPECT_EQ(a.action, b.action);
  EXPECT_EQ(a.embedding, b.embedding);
  EXPECT_EQ(a.probabilities, b.probabilities);
  EXPECT_EQ(d.class_index("fall"), 1);
  EXPECT_EQ(d.class_index("drink"), -1);
  // Too few frames for the segments, and a file of another kind: errors that say so.
  EXPECT_THROW(d.recognise(xs[4].features.data(), 2), Error);
  const std::string other = work_dir("action_classifier") + "/other.safetensors";
  nn::SafeTensorsWriter w;
  w.set_metadata("kind", "cphoi");
  w.write(other);
  try {
    eval::ActionClassifier::load(other);
    ADD_FAILURE() << "loaded a file of another kind";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not an action classifier"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hoidini::test
