// GRAB sequences as interaction Sequences (the paper profile's training data, spec 12.2-12.4).
//
// GRAB and SMPL-X are licensed and user-supplied. GRAB's .npz files hold pickled nested dicts; the
// reader takes them after scripts/grab_flatten.py made them plain (keys "body.params.transl", ...,
// strings as '<u4' code points, "flatten_version" = 1) and refuses unflattened ones (docs/grab.md).
// data/grab_import.h makes a dataset of a folder of them.
//
// What one sequence becomes (all in GRAB's world frame, which is ours: metres, Z up):
// - frames: every (framerate / fps)-th frame, 120 -> 20 fps by stride 6;
// - body: SMPL-X with beta = 0, the body params' global_orient and body_pose and the hands'
//   lhand/rhand.params.fullpose (the reference's FK inputs); jaw and eyes stay 0. GRAB's poses are in
//   SMPL-X's frame: root R0 -> R0 C^T, joints Rj -> C Rj C^T (C = BodyModel::source_rotation); the
//   root translation is the pelvis world position (transl + the rest pelvis), joints from our FK;
// - object: GRAB's v_world = v_rest R + t (row vectors) stored as R^T (column convention);
// - contacts: contact.body labels above a threshold on each hand's 778 MANO-ordered SMPL-X vertices,
//   counted per anchor region (closest_anchor_per_vertex), an anchor on when its count is > 0;
// - local points: per frame and anchor, the rest-frame position of the object vertex (object
//   simplified to 4000 faces) nearest to the posed SMPL-X anchor vertex. The reference takes the
//   anchors from GRAB's standalone MANO hands (per-subject templates); ours come from the SMPL-X body
//   whose motion is stored, so contacts, points and body agree;
// - table: geometry::Table from corner vertices of the table mesh posed at frame 0;
// - the table-proximity cut of spec 12.4 with its last valid frame INCLUDED (fixes spec 16.10).
// Every problem raises hoidini::Error naming the file (and the key).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "body/body_model.h"
#include "body/smplx_loader.h"
#include "data/grab_prompts.h"
#include "data/sequence.h"
#include "geometry/mesh.h"

namespace hoidini::data {

inline constexpr int kGrabFlattenVersion = 1;
// Corner vertex ids of GRAB's table.ply (spec 11.1), and the ids used when the first four are
// clockwise seen from +z.
inline constexpr std::array<int64_t, 4> kGrabTableCorners = {15958, 3180, 2, 12765};
inline constexpr std::array<int64_t, 4> kGrabTableCornersFallback = {5323, 8513, 21277, 18092};

struct GrabOptions {
  double fps = 20;  // the file's framerate must be a whole multiple
  bool proximity_cut = true;
  double proximity_threshold = 0.85;  // th_rel of spec 12.4
  double contact_threshold = 0;       // a body vertex whose label is above it touches the object
  int64_t object_faces = 4000;        // the local points' object mesh (spec 12.3); at least 4
  std::array<int64_t, 4> table_corners = kGrabTableCorners;
  std::array<int64_t, 4> table_corners_fallback = kGrabTableCornersFallback;
};

// The SMPL-X body and the hand data the reader needs besides the BodyModel.
struct GrabBody {
  body::BodyModel model;
  std::array<std::vector<int32_t>, 2> mano;  // per hand (left, right): SMPL-X ids of the 778 MANO vertices
  std::vector<int32_t> closest_anchor;       // per MANO vertex: its anchor, in [0, 30)
};
// Loads the model (smplx_loader.h) and, from the same files, the MANO vertex ids (paths.hand_ids)
// and "closest_anchor_per_vertex" (paths.anchors).
GrabBody load_grab_body(const body::SmplxPaths& paths, const body::SmplxOptions& options = {});

// Object meshes by GRAB object name (<mesh_dir>/<name>.ply, GRAB's contact_meshes), each loaded
// and simplified once, and <mesh_dir>/table.ply's vertices in the file's order (corner ids index them).
class GrabMeshes {
 public:
  struct Object {
    std::string path;           // the mesh file
    geometry::Mesh simplified;  // file coordinates = the object rest frame
  };
  GrabMeshes(std::string mesh_dir, int64_t object_faces);
  const Object& object(const std::string& name);
  const std::vector<float>& table_vertices();  // [V, 3]
  const std::string& table_path() const { return table_path_; }

 private:
  std::string mesh_dir_, table_path_;
  int64_t object_faces_;
  std::map<std::string, Object> objects_;
  std::vector<float> table_;
};

// Spec 12.4: the frames whose pelvis y is below th * max(y) + (1 - th) * min(y); returns the first
// and the LAST such frame, both kept (the reference drops the last). All frames when none qualifies
// (y constant).
std::pair<int64_t, int64_t> proximity_cut(const std::vector<double>& pelvis_y, double threshold);

struct GrabSequenceInfo {
  int64_t source_frames = 0;            // in the file
  int64_t stride = 0;                   // framerate / fps
  int64_t cut_first = 0, cut_last = 0;  // kept frames, inclusive, in subsampled frames
  bool table_fallback = false;          // the fallback corner ids were used
};

// Reads one flattened GRAB sequence; `id` names it (e.g. "s1/mug_drink_1").
Sequence read_grab_sequence(const std::string& path, const std::string& id, const GrabBody& body,
                            GrabMeshes& meshes, const GrabPrompts& prompts, const GrabOptions& options = {},
                            GrabSequenceInfo* info = nullptr);

// The sequence's motion_intent alone (the importer skips intents without reading the motion).
std::string read_grab_intent(const std::string& path);

}  // namespace hoidini::data
