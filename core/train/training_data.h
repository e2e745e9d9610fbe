// What the trainer reads: a dataset's train and val sequences (world space, core/data/sequence.h),
// each sequence's object mesh centred at its vertex mean (the object encoder's input frame, spec
// 12.6), and a fingerprint of every byte that training depends on. Turning a window into the
// network's inputs (features, root transform, point cloud) is also here, so training, the
// normaliser fit and validation share one pipeline.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "data/sequence.h"
#include "data/windows.h"
#include "geometry/mesh.h"
#include "nn/rng.h"

namespace hoidini::train {

// An object name of a sequence -> its mesh file. Library names are resolved by the caller (the core
// library does not know where the assets live).
using ObjectResolver = std::function<std::string(const std::string& object)>;

class TrainingData {
 public:
  // Loads the "train" and "val" splits (the "test" split is never read). Throws Error when the
  // train split is empty or a sequence or mesh cannot be read.
  static TrainingData load(const std::string& dir, const ObjectResolver& resolve);

  const std::vector<data::Sequence>& train() const { return train_; }
  const std::vector<data::Sequence>& val() const { return val_; }
  // The centred mesh of a sequence's object.
  const geometry::Mesh& object(const data::Sequence& s) const { return meshes_.at(s.object); }
  // FNV-1a 64 over index.json, the train and val sequence files and the mesh files, as 16 hex digits.
  const std::string& fingerprint() const { return fingerprint_; }
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_, fingerprint_;
  std::vector<data::Sequence> train_, val_;
  std::map<std::string, geometry::Mesh> meshes_;
};

// The network's view of one window of context + pred frames.
struct Window {
  std::vector<float> features;         // [frames, 721], not normalised
  std::array<float, 16> root_tfm{};    // world root transform of the window's first frame (spec 3.4)
  std::vector<float> points, normals;  // [n_points, 3], centred object surface samples
};

struct WindowOptions {
  int64_t frames = 115;  // context_len + pred_len
  int64_t n_points = 512;
  bool augment = true;  // the plane and cloud augmentations below (off for validation)
  data::PlaneAugmentOptions plane;
  data::CloudAugmentOptions cloud;
};

// Encodes frames [start, start + frames) of s (plane-augmented when options.augment), computes the
// root transform of its first frame from the features, and samples (and augments) the point cloud.
// All randomness comes from rng, in a fixed order.
Window make_window(const TrainingData& data, const data::Sequence& s, int64_t start,
                   const WindowOptions& options, nn::Rng& rng, bool with_cloud = true);

}  // namespace hoidini::train
