#include "data/grab_reader.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <tuple>

#include "body/kinematics.h"
#include "body/mat3.h"
#include "body/rotations.h"
#include "body/skinning.h"
#include "geometry/decimate.h"
#include "geometry/mesh_io.h"
#include "geometry/table.h"
#include "io/json_file.h"
#include "io/npz.h"
#include "io/ply_vertices.h"
#include "nn/arena.h"

namespace hoidini::data {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kJ = body::kJoints, kA = body::kAnchors, kAH = body::kAnchorsPerHand;


// ---- flattened npz access ----

// The keys every sequence needs.
const char* const kRequiredKeys[] = {"framerate",
                                     "motion_intent",
                                     "body.params.transl",
                                     "body.params.global_orient",
                                     "body.params.body_pose",
                                     "lhand.params.fullpose",
                                     "rhand.params.fullpose",
                                     "object.params.transl",
                                     "object.params.global_orient",
                                     "table.params.transl",
                                     "table.params.global_orient",
                                     "contact.body"};

std::string read_string(const io::NpzFile& f, const std::string& key) {
  const io::NpyArray a = f.get(key);
  HOI_CHECK(a.is_integer() && a.shape.size() == 1, a.origin, " has dtype ", io::npy_dtype_name(a.dtype),
            " and shape ", a.shape_str(), "; expected a string as 1-D Unicode code points (grab_flatten.py)");
  std::string s;
  for (int64_t c : a.values<int64_t>()) {
    HOI_CHECK(c > 0 && c < 0x110000, a.origin, ": ", c, " is not a Unicode code point");
    if (c < 0x80) {
      s += static_cast<char>(c);
    } else if (c < 0x800) {
      s += static_cast<char>(0xC0 | (c >> 6));
      s += static_cast<char>(0x80 | (c & 0x3F));
    } else if (c < 0x10000) {
      s += static_cast<char>(0xE0 | (c >> 12));
      s += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
      s += static_cast<char>(0x80 | (c & 0x3F));
    } else {
      s += static_cast<char>(0xF0 | (c >> 18));
      s += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
      s += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
      s += static_cast<char>(0x80 | (c & 0x3F));
    }
  }
  return s;
}

double read_scalar(const io::NpzFile& f, const std::string& key) {
  const io::NpyArray a = f.get(key);
  HOI_CHECK(a.numel() == 1 && a.shape.size() <= 1, a.origin, " has shape ", a.shape_str(),
            "; expected a number");
  return a.values<double>()[0];
}

// A (frames, cols) array as doubles, C order.
std::vector<double> read_matrix(const io::NpzFile& f, const std::string& key, int64_t frames, int64_t cols) {
  const io::NpyArray a = f.get(key);
  HOI_CHECK(a.shape == (std::vector<int64_t>{frames, cols}), a.origin, " has shape ", a.shape_str(),
            "; expected (", frames, ", ", cols, ")");
  std::vector<double> v = a.values<double>();
  for (double x : v) HOI_CHECK(std::isfinite(x), a.origin, " has a non-finite value");
  return v;
}

// Element (r, c) of a 2-D array without converting the whole of it (contact.body is T x 10475).
double element(const io::NpyArray& a, int64_t r, int64_t c) {
  const int64_t i = a.fortran_order ? c * a.shape[0] + r : r * a.shape[1] + c;
  const uint8_t* p = a.data() + i * io::npy_dtype_size(a.dtype);
  auto get = [p]<class T>(T) {
    T v;
    std::memcpy(&v, p, sizeof(T));
    return static_cast<double>(v);
  };
  switch (a.dtype) {
    case io::NpyDType::F8:
      return get(double{});
    case io::NpyDType::F4:
      return get(float{});
    case io::NpyDType::I8:
      return get(int64_t{});
    case io::NpyDType::I4:
      return get(int32_t{});
    case io::NpyDType::U8:
      return get(uint64_t{});
    case io::NpyDType::U4:
      return get(uint32_t{});
  }
  return 0;
}

void aa_to_matrix(double* r, const double* aa) {
  body::axis_angle_to_matrix<double>(r, aa);
}

std::string stem(const std::string& path) {
  return fs::path(path).stem().string();
}

// The file, refused unless grab_flatten.py wrote it in this reader's version.
io::NpzFile open_flattened(const std::string& path) {
  HOI_CHECK(fs::is_regular_file(path), path, ": no such file");
  io::NpzFile f(path);
  HOI_CHECK(!f.contains("body"), path,
            ": an unflattened GRAB file (its 'body' entry is a pickled dict); flatten it first with "
            "/usr/bin/python3 scripts/grab_flatten.py");
  HOI_CHECK(f.contains("flatten_version"), path,
            ": not a flattened GRAB sequence (no 'flatten_version'; see scripts/grab_flatten.py)");
  const double version = read_scalar(f, "flatten_version");
  HOI_CHECK(version == kGrabFlattenVersion, path, ": flatten_version ", version, "; this reader reads ",
            kGrabFlattenVersion);
  return f;
}

}  // namespace

// ---- body ----

GrabBody load_grab_body(const body::SmplxPaths& paths, const body::SmplxOptions& options) {
  GrabBody b;
  b.model = body::load_smplx(paths, options);
  const json ids = io::read_json_file(paths.hand_ids, "hand vertex ids");
  for (int h = 0; h < 2; ++h) {
    const char* key = h == 0 ? "left_hand" : "right_hand";
    // load_smplx has checked the lists; only their values are taken here.
    b.mano[h] = ids.at(key).get<std::vector<int32_t>>();
  }
  const json anchors = io::read_json_file(paths.anchors, "anchors");
  const auto it = anchors.find("closest_anchor_per_vertex");
  HOI_CHECK(it != anchors.end() && it->is_array(), paths.anchors,
            ": key 'closest_anchor_per_vertex' (an array of 778 anchor indices) is missing");
  HOI_CHECK(it->size() == body::kManoVertices, paths.anchors, ": key 'closest_anchor_per_vertex' has ",
            it->size(), " entries; expected ", body::kManoVertices);
  for (const auto& e : *it) {
    HOI_CHECK(e.is_number_integer() && e.get<int64_t>() >= 0 && e.get<int64_t>() < kAH, paths.anchors,
              ": key 'closest_anchor_per_vertex' holds ", e.dump(), "; expected anchor indices in [0, ", kAH,
              ")");
    b.closest_anchor.push_back(e.get<int32_t>());
  }
  return b;
}

// ---- meshes ----

GrabMeshes::GrabMeshes(std::string mesh_dir, int64_t object_faces)
    : mesh_dir_(std::move(mesh_dir)), table_path_(mesh_dir_ + "/table.ply"), object_faces_(object_faces) {
  HOI_CHECK(object_faces_ >= 4, "GRAB reader: object_faces must be at least 4, got ", object_faces_);
}

const GrabMeshes::Object& GrabMeshes::object(const std::string& name) {
  if (const auto it = objects_.find(name); it != objects_.end()) return it->second;
  const std::string path = mesh_dir_ + "/" + name + ".ply";
  HOI_CHECK(fs::is_regular_file(path), "GRAB object '", name, "': no mesh ", path,
            " (the mesh folder must hold GRAB's contact_meshes/<object>.ply)");
  geometry::MeshLoadOptions load;
  load.units = geometry::Units::Metres;  // GRAB's poses are in metres of the file's coordinates
  Object o{fs::absolute(path).lexically_normal().string(),
           geometry::decimate(geometry::load_mesh(path, load).mesh, object_faces_).mesh};
  return objects_.emplace(name, std::move(o)).first->second;
}

const std::vector<float>& GrabMeshes::table_vertices() {
  if (table_.empty()) {
    HOI_CHECK(fs::is_regular_file(table_path_), "GRAB table: no mesh ", table_path_);
    table_ = io::read_ply_vertices(table_path_);
  }
  return table_;
}

// ---- the cut ----

// The reference cuts to [start, end) with end = the last valid frame, dropping it (spec 16.10, a
// suspected off-by-one); we keep [first, last].
std::pair<int64_t, int64_t> proximity_cut(const std::vector<double>& pelvis_y, double threshold) {
  HOI_CHECK(!pelvis_y.empty(), "proximity cut: no frames");
  const auto [lo, hi] = std::minmax_element(pelvis_y.begin(), pelvis_y.end());
  const double limit = *hi * threshold + *lo * (1 - threshold);
  int64_t first = -1, last = -1;
  for (int64_t f = 0; f < static_cast<int64_t>(pelvis_y.size()); ++f)
    if (pelvis_y[f] < limit) {
      if (first < 0) first = f;
      last = f;
    }
  if (first < 0) return {0, static_cast<int64_t>(pelvis_y.size()) - 1};
  return {first, last};
}

// ---- one sequence ----

Sequence read_grab_sequence(const std::string& path, const std::string& id, const GrabBody& body,
                            GrabMeshes& meshes, const GrabPrompts& prompts, const GrabOptions& options,
                            GrabSequenceInfo* info) {
  HOI_CHECK(options.fps > 0, "GRAB reader: fps must be positive");
  const io::NpzFile f = open_flattened(path);
  std::string missing;
  for (const char* k : kRequiredKeys)
    if (!f.contains(k)) missing += std::string(missing.empty() ? "" : ", ") + k;
  HOI_CHECK(missing.empty(), path, ": missing keys: ", missing);

  // Frames and stride.
  const double framerate = read_scalar(f, "framerate");
  const double ratio = framerate / options.fps;
  const int64_t stride = std::llround(ratio);
  HOI_CHECK(stride >= 1 && std::abs(ratio - static_cast<double>(stride)) < 1e-9, path, ": framerate ",
            framerate, " is not a whole multiple of ", options.fps, " fps");
  const io::NpyArray transl_a = f.get("body.params.transl");
  HOI_CHECK(transl_a.shape.size() == 2 && transl_a.shape[1] == 3 && transl_a.shape[0] > 0, transl_a.origin,
            " has shape ", transl_a.shape_str(), "; expected (T, 3)");
  const int64_t T = transl_a.shape[0], F = (T + stride - 1) / stride;
  if (f.contains("n_frames")) {
    const double n = read_scalar(f, "n_frames");
    HOI_CHECK(n == static_cast<double>(T), path, ": n_frames is ", n, " but body.params.transl has ", T,
              " rows");
  }
  const std::vector<double> transl = read_matrix(f, "body.params.transl", T, 3),
                            root_aa = read_matrix(f, "body.params.global_orient", T, 3),
                            body_aa = read_matrix(f, "body.params.body_pose", T, 63),
                            lhand_aa = read_matrix(f, "lhand.params.fullpose", T, 45),
                            rhand_aa = read_matrix(f, "rhand.params.fullpose", T, 45),
                            obj_t = read_matrix(f, "object.params.transl", T, 3),
                            obj_aa = read_matrix(f, "object.params.global_orient", T, 3),
                            table_t = read_matrix(f, "table.params.transl", T, 3),
                            table_aa = read_matrix(f, "table.params.global_orient", T, 3);
  const io::NpyArray contact = f.get("contact.body");
  const int64_t nv = body.model.num_vertices();
  HOI_CHECK(contact.shape == (std::vector<int64_t>{T, nv}), contact.origin, " has shape ",
            contact.shape_str(), "; expected (", T, ", ", nv, ") (frames, vertices of ", body.model.name,
            ")");

  const std::string intent = read_string(f, "motion_intent");
  const std::string object = f.contains("object.object_mesh") ? stem(read_string(f, "object.object_mesh"))
                                                              : read_string(f, "obj_name");
  HOI_CHECK(!object.empty(), path, ": the object name is empty");

  // Local rotations in the body frame: root R0 C^T, the others C Rj C^T.
  double C[9];
  for (int k = 0; k < 9; ++k) C[k] = body.model.source_rotation[k];
  std::vector<double> local(static_cast<size_t>(F * kJ * 9)), pelvis(static_cast<size_t>(F * 3));
  double rest_pelvis[3];  // the rest pelvis in SMPL-X's frame: C^T J0
  {
    const double j0[3] = {body.model.rest_joints[0], body.model.rest_joints[1], body.model.rest_joints[2]};
    body::mat3_tvec(rest_pelvis, C, j0);
  }
  for (int64_t t = 0; t < F; ++t) {
    const int64_t s = t * stride;
    for (int j = 0; j < kJ; ++j) {
      const double* aa = j == 0                          ? &root_aa[s * 3]
                         : j < body::kLeftHandFirstJoint ? &body_aa[s * 63 + (j - 1) * 3]
                         : j < body::kRightHandFirstJoint
                             ? &lhand_aa[s * 45 + (j - body::kLeftHandFirstJoint) * 3]
                             : &rhand_aa[s * 45 + (j - body::kRightHandFirstJoint) * 3];
      double R[9], tmp[9];
      aa_to_matrix(R, aa);
      double* out = &local[(t * kJ + j) * 9];
      if (j == 0) {
        body::mat3_mul_abt(out, R, C);
      } else {
        body::mat3_mul(tmp, C, R);
        body::mat3_mul_abt(out, tmp, C);
      }
    }
    // SMPL-X rotates the root about the rest pelvis, then adds transl (spec 1, "trans := pelvis").
    for (int k = 0; k < 3; ++k) pelvis[t * 3 + k] = transl[s * 3 + k] + rest_pelvis[k];
  }

  // The cut, on the pelvis y of every subsampled frame.
  int64_t first = 0, last = F - 1;
  if (options.proximity_cut) {
    std::vector<double> y(F);
    for (int64_t t = 0; t < F; ++t) y[t] = pelvis[t * 3 + 1];
    std::tie(first, last) = proximity_cut(y, options.proximity_threshold);
  }
  const int64_t n = last - first + 1;
  const nn::Shape rot_shape{n, kJ, 3, 3}, joint_shape{n, kJ, 3};
  const double* local_cut = &local[first * kJ * 9];
  const double* pelvis_cut = &pelvis[first * 3];
  std::vector<double> global(static_cast<size_t>(n * kJ * 9)), joints(static_cast<size_t>(n * kJ * 3)),
      anchors(static_cast<size_t>(n * kA * 3)), pose(static_cast<size_t>(n * kJ * 3));
  body::forward_kinematics<double>({global.data(), rot_shape}, {joints.data(), joint_shape},
                                   {local_cut, rot_shape}, {pelvis_cut, nn::Shape{n, 3}},
                                   {body.model.rest_joints.data(), nn::Shape{kJ, 3}});
  body::local_rotations_to_pose<double>({pose.data(), joint_shape}, {local_cut, rot_shape});
  const body::SkinSet anchor_set(body.model, {body.model.anchors.begin(), body.model.anchors.end()});
  nn::Arena arena;
  body::skin_forward<double>(
      {anchors.data(), nn::Shape{n, kA, 3}}, {}, anchor_set, {global.data(), rot_shape},
      {joints.data(), joint_shape},
      body.model.has_pose_dirs() ? nn::CView<double>(local_cut, rot_shape) : nn::CView<double>(), arena);

  const GrabMeshes::Object* obj = nullptr;
  try {
    obj = &meshes.object(object);
  } catch (const Error& e) {
    HOI_FAIL(path, ": ", e.what());
  }

  Sequence seq;
  seq.id = id;
  seq.object = obj->path;
  seq.action = intent;
  seq.body = "smplx";
  seq.fps = options.fps;
  seq.prompt = prompts.prompt(id, intent, object);
  seq.pose.assign(pose.begin(), pose.end());
  seq.joints.assign(joints.begin(), joints.end());
  seq.trans.assign(pelvis_cut, pelvis_cut + n * 3);

  // Object: GRAB's v R + t is R^T v + t. Local points: the nearest simplified-mesh vertex to each
  // anchor, found in the rest frame, R (a - t), where distances are the same as in the world.
  const geometry::Mesh& mesh = obj->simplified;
  const int64_t mv = mesh.num_vertices();
  seq.object_rot.resize(n * 9);
  seq.object_trans.resize(n * 3);
  seq.local_points.resize(n * kA * 3);
  for (int64_t t = 0; t < n; ++t) {
    const int64_t s = (first + t) * stride;
    double R[9];
    aa_to_matrix(R, &obj_aa[s * 3]);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) seq.object_rot[t * 9 + r * 3 + c] = static_cast<float>(R[c * 3 + r]);
    for (int k = 0; k < 3; ++k) seq.object_trans[t * 3 + k] = static_cast<float>(obj_t[s * 3 + k]);
    for (int a = 0; a < kA; ++a) {
      double d[3], q[3];
      for (int k = 0; k < 3; ++k) d[k] = anchors[(t * kA + a) * 3 + k] - obj_t[s * 3 + k];
      body::mat3_vec(q, R, d);
      int64_t best = 0;
      double best_d = std::numeric_limits<double>::infinity();
      for (int64_t v = 0; v < mv; ++v) {
        const float* p = mesh.vertex(v);
        const double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
        const double dist = dx * dx + dy * dy + dz * dz;
        if (dist < best_d) best_d = dist, best = v;
      }
      std::copy(mesh.vertex(best), mesh.vertex(best) + 3, &seq.local_points[(t * kA + a) * 3]);
    }
  }

  // Contacts pooled per anchor region (spec 12.2).
  seq.contacts.assign(n * kA, 0.0f);
  bool hand_used[2] = {false, false};
  for (int64_t t = 0; t < n; ++t) {
    const int64_t s = (first + t) * stride;
    for (int h = 0; h < 2; ++h) {
      int count[kAH] = {};
      for (int i = 0; i < body::kManoVertices; ++i)
        if (element(contact, s, body.mano[h][i]) > options.contact_threshold) ++count[body.closest_anchor[i]];
      for (int a = 0; a < kAH; ++a)
        if (count[a] > 0) seq.contacts[t * kA + h * kAH + a] = 1, hand_used[h] = true;
    }
  }
  seq.hand = hand_used[0] && !hand_used[1] ? "left" : hand_used[1] && !hand_used[0] ? "right" : "both";

  // Table (spec 11.1): posed at frame 0, v R + t; the fallback ids when the first are clockwise.
  const std::vector<float>& tv = meshes.table_vertices();
  const int64_t table_nv = static_cast<int64_t>(tv.size() / 3);
  double TR[9];
  aa_to_matrix(TR, &table_aa[0]);
  auto corners_of = [&](const std::array<int64_t, 4>& ids) {
    std::array<geometry::Vec3d, 4> c{};
    for (int i = 0; i < 4; ++i) {
      HOI_CHECK(ids[i] >= 0 && ids[i] < table_nv, meshes.table_path(), ": table corner id ", ids[i],
                " is out of range [0, ", table_nv, ")");
      const double v[3] = {tv[ids[i] * 3], tv[ids[i] * 3 + 1], tv[ids[i] * 3 + 2]};
      body::mat3_tvec(c[i].data(), TR, v);
      for (int k = 0; k < 3; ++k) c[i][k] += table_t[k];
    }
    return c;
  };
  std::array<geometry::Vec3d, 4> corners = corners_of(options.table_corners);
  using namespace geometry;
  const bool fallback = cross(corners[1] - corners[0], corners[2] - corners[1])[2] < 0;
  if (fallback) corners = corners_of(options.table_corners_fallback);
  // A tabletop's corners lie on one plane up to the mesh's rounding: put the fourth on the first three's.
  const Vec3d normal = normalized(cross(corners[1] - corners[0], corners[2] - corners[0]));
  const double off = dot(corners[3] - corners[0], normal);
  HOI_CHECK(std::abs(off) < 1e-3, meshes.table_path(), ": the table corners are ", off, " m off one plane");
  corners[3] = corners[3] - off * normal;
  try {
    static_cast<void>(Table(corners));
  } catch (const Error& e) {
    HOI_FAIL(meshes.table_path(), ": corner ids do not make a tabletop (", e.what(), ")");
  }
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 3; ++k) seq.table[i * 3 + k] = static_cast<float>(corners[i][k]);

  try {
    seq.validate();
  } catch (const Error& e) {
    HOI_FAIL(path, ": ", e.what(), " (", F, " frames at ", options.fps, " fps, ", n, " after the cut)");
  }
  if (info) *info = {T, stride, first, last, fallback};
  return seq;
}

std::string read_grab_intent(const std::string& path) {
  return read_string(open_flattened(path), "motion_intent");
}

}  // namespace hoidini::data
