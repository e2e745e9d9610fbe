#include "data/grab_import.h"

#include <algorithm>
#include <filesystem>

#include "data/grab_prompts.h"
#include "nn/check.h"

namespace hoidini::data {

namespace {

namespace fs = std::filesystem;

bool contains(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

}  // namespace

std::vector<std::string> find_grab_sequences(const std::string& dir) {
  HOI_CHECK(fs::is_directory(dir), dir, ": no such folder (the flattened GRAB sequences)");
  std::vector<std::string> ids;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file() || e.path().extension() != ".npz") continue;
    const fs::path rel = fs::relative(e.path(), dir);
    HOI_CHECK(std::distance(rel.begin(), rel.end()) == 2, e.path().string(),
              ": expected <subject>/<name>.npz below ", dir, ", as GRAB's grab/ folder holds them");
    ids.push_back(fs::path(rel).replace_extension().generic_string());
  }
  std::sort(ids.begin(), ids.end());
  HOI_CHECK(!ids.empty(), dir,
            ": no <subject>/<name>.npz below the folder (flatten GRAB with scripts/grab_flatten.py)");
  return ids;
}

body::SmplxPaths grab_smplx_paths(const std::string& model_or_dir) {
  const bool dir = fs::is_directory(model_or_dir);
  const fs::path folder = dir ? fs::path(model_or_dir) : fs::path(model_or_dir).parent_path();
  const body::SmplxPaths p = {dir ? (folder / "SMPLX_NEUTRAL.npz").string() : model_or_dir,
                              (folder / "mano_smplx_vertex_ids.json").string(),
                              (folder / "smplx_vert_segmentation.json").string(),
                              (folder / "mano_contact_anchors_data.json").string()};
  for (const std::string* f : {&p.model, &p.hand_ids, &p.segmentation, &p.anchors})
    HOI_CHECK(fs::is_regular_file(*f), *f, ": no such file (the SMPL-X files, docs/grab.md)");
  return p;
}

GrabImportReport import_grab(const GrabImportOptions& o) {
  const std::vector<std::string> ids = find_grab_sequences(o.grab_dir);
  for (const auto& s : o.test_subjects)
    HOI_CHECK(!contains(o.val_subjects, s), "GRAB import: subject ", s,
              " is both a test and a validation subject");
  const GrabBody body = load_grab_body(o.smplx, o.smplx_options);
  GrabMeshes meshes(o.mesh_dir, o.read.object_faces);
  const GrabPrompts prompts = o.prompts_csv.empty() ? GrabPrompts() : GrabPrompts::read_csv(o.prompts_csv);
  Dataset ds = Dataset::create(o.out_dir);
  GrabImportReport report;
  for (const std::string& id : ids) {
    const std::string subject = id.substr(0, id.find('/'));
    const std::string path = o.grab_dir + "/" + id + ".npz";
    if ((!o.subjects.empty() && !contains(o.subjects, subject)) ||
        contains(o.skip_intents, read_grab_intent(path))) {
      ++report.skipped;
      continue;
    }
    GrabSequenceInfo info;
    const Sequence s = read_grab_sequence(path, id, body, meshes, prompts, o.read, &info);
    const std::string split = contains(o.test_subjects, subject)  ? "test"
                              : contains(o.val_subjects, subject) ? "val"
                                                                  : "train";
    fs::create_directories(fs::path(o.out_dir) / subject);  // the dataset keeps GRAB's subject folders
    ds.add(s, split);
    ++report.imported;
    report.frames += s.frames();
    if (o.on_sequence) o.on_sequence(s, info, split);
  }
  HOI_CHECK(report.imported > 0, o.grab_dir, ": no sequence left to import (", report.skipped,
            " skipped by subject or intent)");
  ds.write_index();
  return report;
}

}  // namespace hoidini::data
