// A dataset of human-object interaction sequences, shared by the synthetic generator, the GRAB
// reader and the trainer. A sequence is stored in WORLD coordinates (DESIGN.md 4: metres, Z up,
// column-convention rotations, 20 fps): the trainer cuts windows, augments them (xy-plane
// rotation/translation) and only then encodes them into the 721 features (core/repr).
//
// On disk: a folder with index.json (one entry per sequence) and one safetensors file per sequence
// (tensors pose, trans, joints, object_rot, object_trans, contacts, local_points, table; metadata
// id, prompt, object, action, hand, body, fps).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "repr/features.h"

namespace hoidini::data {

struct Sequence {
  std::string id;
  std::string prompt;
  std::string object;  // library object name, or a mesh path
  std::string action;  // e.g. "lift", "drink"; free text for other sources
  std::string hand;    // "left", "right" or "both"
  std::string body = "builtin";
  double fps = 20;
  std::vector<float> pose;          // [F, 52, 3] axis-angle local rotations
  std::vector<float> trans;         // [F, 3] pelvis world position
  std::vector<float> joints;        // [F, 52, 3] world joint positions (forward kinematics of the body)
  std::vector<float> object_rot;    // [F, 3, 3] v_world = R v_rest + t
  std::vector<float> object_trans;  // [F, 3]
  std::vector<float> contacts;      // [F, 60] 0/1
  std::vector<float> local_points;  // [F, 60, 3] each anchor's contact point in the object rest frame
  std::array<float, 12> table{};    // the tabletop's 4 corners (geometry::Table), counter-clockwise

  int64_t frames() const { return static_cast<int64_t>(trans.size() / 3); }
  // Sizes consistent, values finite, at least 3 frames; throws Error naming the field.
  void validate() const;
  // Views of frames [first, first + count) for repr::encode (rotations as axis-angle).
  repr::Motion<const float> motion(int64_t first, int64_t count) const;
};

void write_sequence(const std::string& path, const Sequence& s);
Sequence read_sequence(const std::string& path);

struct DatasetEntry {
  std::string id, file;                             // file relative to the dataset folder
  std::string prompt, object, action, hand, split;  // split: "train", "val" or "test"
  int64_t frames = 0;
};

class Dataset {
 public:
  // Reads <dir>/index.json; every entry's file must exist.
  static Dataset open(const std::string& dir);
  // An empty dataset to be filled with add() and written with write_index().
  static Dataset create(const std::string& dir);

  const std::string& dir() const { return dir_; }
  const std::vector<DatasetEntry>& entries() const { return entries_; }
  std::vector<DatasetEntry> split(const std::string& name) const;
  Sequence load(const DatasetEntry& e) const;
  // Writes the sequence next to the index and records it.
  void add(const Sequence& s, const std::string& split);
  void write_index() const;

 private:
  std::string dir_;
  std::vector<DatasetEntry> entries_;
};

}  // namespace hoidini::data
