// A folder of flattened GRAB sequences as an interaction dataset (data/sequence.h), split by subject
// as the reference splits it (spec 12.5): s10 is the test subject, the others train, and the `lift`
// sequences are left out. A validation subject is taken from the training ones (the reference has none).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "body/smplx_loader.h"
#include "data/grab_reader.h"

namespace hoidini::data {

struct GrabImportOptions {
  std::string grab_dir;     // flattened sequences as <subject>/<name>.npz (scripts/grab_flatten.py)
  std::string out_dir;      // the dataset; its index is replaced
  std::string mesh_dir;     // GRAB's contact_meshes: <object>.ply and table.ply
  std::string prompts_csv;  // grab_prompts.csv, or "" for templated prompts (data/grab_prompts.h)
  body::SmplxPaths smplx;
  body::SmplxOptions smplx_options;
  std::vector<std::string> subjects;  // imported subjects; empty: all
  std::vector<std::string> test_subjects = {"s10"};
  std::vector<std::string> val_subjects = {"s9"};
  std::vector<std::string> skip_intents = {"lift"};  // the reference's splits exclude them
  GrabOptions read;
  // Called after each imported sequence.
  std::function<void(const Sequence&, const GrabSequenceInfo&, const std::string& split)> on_sequence;
};

struct GrabImportReport {
  int64_t imported = 0, frames = 0, skipped = 0;  // skipped: by subject or intent
};

// The sequence ids below a folder of flattened files: "<subject>/<name>" for every
// <subject>/<name>.npz, sorted. A file not one folder deep is an error.
std::vector<std::string> find_grab_sequences(const std::string& dir);

// The SMPL-X files from a model file or a folder: the model (SMPLX_NEUTRAL.npz in a folder) and, next
// to it, mano_smplx_vertex_ids.json (scripts/smplx_pickles_to_json.py), smplx_vert_segmentation.json
// and mano_contact_anchors_data.json. Missing files raise an Error naming them.
body::SmplxPaths grab_smplx_paths(const std::string& model_or_dir);

GrabImportReport import_grab(const GrabImportOptions& options);

}  // namespace hoidini::data
