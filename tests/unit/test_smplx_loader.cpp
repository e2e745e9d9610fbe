// The SMPL-X loader and its .npy/.npz reader, on fixtures that numpy and zipfile write
// (tests/reference/smplx_synth.py): every dtype and order, stored and deflated entries, every refused
// kind and error path, the closed hand meshes, the anchors and the parts.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "body/smplx_loader.h"
#include "geometry/mesh.h"
#include "geometry/topology.h"
#include "io/npz.h"
#include "support/errors.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

namespace fs = std::filesystem;
using body::BodyModel;
using body::HandMesh;
using nlohmann::json;

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// This process's scratch directory: ctest runs each test as its own process, possibly in parallel,
// and the fixtures are rewritten by each, so every process writes its own; removed at exit.
const std::string& scratch() {
  struct Dir {
    std::string path = work_dir("smplx_" + std::to_string(::getpid()));
    ~Dir() { fs::remove_all(path); }
  };
  static const Dir dir;
  return dir.path;
}

// Runs `/usr/bin/python3 <script> args` and fails the test with its output when it fails.
void run_python(const std::string& script, const std::string& args) {
  const std::string log = scratch() + "/python.log";
  const std::string cmd = std::string(HOIDINI_PYTHON) + " " + script + " " + args + " > " + log + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd << "\n" << read_text(log);
}

// The fixture directory of one smplx_synth.py command, written once per test process.
std::string fixtures(const std::string& cmd) {
  static std::map<std::string, std::string> done;
  if (!done.count(cmd)) {
    const std::string dir = scratch() + "/" + cmd;
    run_python(std::string(HOIDINI_REFERENCE_DIR) + "/smplx_synth.py", cmd + " " + dir);
    done[cmd] = dir;
  }
  return done[cmd];
}

std::vector<uint8_t> read_bytes(const std::string& path) {
  const std::string s = read_text(path);
  return {s.begin(), s.end()};
}

io::NpyArray npy(const std::string& name) {
  const std::string path = fixtures("npy") + "/" + name + ".npy";
  return io::parse_npy(read_bytes(path), path);
}

// ---------------------------------------------------------------------------------------------------
// .npy

TEST(Npy, EveryDtypeInBothOrdersReadsInCOrder) {
  for (const std::string dt : {"f8", "f4", "i8", "i4", "u8", "u4"})
    for (const std::string order : {"c", "f"}) {
      SCOPED_TRACE(dt + "_" + order);
      const io::NpyArray a = npy(dt + "_" + order);
      EXPECT_EQ(std::string(io::npy_dtype_name(a.dtype)), "<" + dt);
      EXPECT_EQ(a.shape, (std::vector<int64_t>{2, 3, 4}));
      EXPECT_EQ(a.fortran_order, order == "f");
      const bool floating = dt[0] == 'f';
      EXPECT_EQ(a.is_integer(), !floating);
      const std::vector<double> v = a.values<double>();
      ASSERT_EQ(v.size(), 24u);
      for (int i = 0; i < 24; ++i) EXPECT_EQ(v[i], floating ? 0.5 * i : i) << i;
      if (!floating) {
        const std::vector<int32_t> i32 = a.values<int32_t>();
        const std::vector<int64_t> i64 = a.values<int64_t>();
        for (int i = 0; i < 24; ++i) EXPECT_TRUE(i32[i] == i && i64[i] == i) << i;
      }
    }
}

TEST(Npy, ShapesOfEveryRank) {
  const io::NpyArray s = npy("scalar");
  EXPECT_TRUE(s.shape.empty());
  EXPECT_EQ(s.values<double>(), std::vector<double>{2.5});
  EXPECT_EQ(s.shape_str(), "()");
  const io::NpyArray e = npy("empty");
  EXPECT_EQ(e.shape, (std::vector<int64_t>{0, 3}));
  EXPECT_TRUE(e.values<float>().empty());
  const io::NpyArray v = npy("vector");
  EXPECT_EQ(v.shape_str(), "(5,)");
  EXPECT_EQ(v.values<int32_t>(), (std::vector<int32_t>{0, 1, 2, 3, 4}));
  const io::NpyArray f = npy("fortran_2d");
  EXPECT_TRUE(f.fortran_order);
  const std::vector<float> fv = f.values<float>();
  for (int i = 0; i < 12; ++i) EXPECT_EQ(fv[i], i);
}

TEST(Npy, HeaderVersionsAndPython2Longs) {
  for (const std::string name : {"v2", "v3"}) {
    const std::vector<double> v = npy(name).values<double>();
    ASSERT_EQ(v.size(), 24u) << name;
    EXPECT_EQ(v[23], 11.5) << name;
  }
  const io::NpyArray p = npy("py2");
  EXPECT_EQ(p.shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(p.values<double>()[5], 5.0);
}

TEST(Npy, IntegersKeepTheirValueOrFail) {
  const io::NpyArray big = npy("big_i8");
  EXPECT_EQ(big.values<int64_t>(), (std::vector<int64_t>{1, 10'000'000'000, -3}));
  EXPECT_EQ(big.values<double>()[1], 1e10);
  EXPECT_TRUE(
      contains(error_of([&] { big.values<int32_t>(); }), "element 1 = 10000000000 does not fit the 32-bit"));
  EXPECT_TRUE(contains(error_of([] { npy("f8_c").values<int32_t>(); }), "holds floating values (<f8)"));
}

TEST(Npy, RefusedKindsSayWhy) {
  const std::string obj = error_of([] { npy("object"); });
  EXPECT_TRUE(contains(obj, "object.npy: is a pickled Python object array (dtype '|O')")) << obj;
  EXPECT_TRUE(contains(error_of([] { npy("big_endian"); }), "unsupported dtype '>f8'"));
  EXPECT_TRUE(contains(error_of([] { npy("unicode"); }), "unsupported dtype '<U2'"));
  EXPECT_TRUE(contains(error_of([] { npy("bool"); }), "unsupported dtype '|b1'"));
  EXPECT_TRUE(contains(error_of([] { npy("structured"); }), "a structured dtype is not supported"));
}

// A valid header around `dict` (padded as numpy pads it) followed by `data_bytes` zero bytes.
std::vector<uint8_t> handmade(const std::string& dict, size_t data_bytes, int version = 1) {
  std::string h = dict;
  const size_t prefix = version == 1 ? 10 : 12;
  while ((prefix + h.size() + 1) % 64) h += ' ';
  h += '\n';
  std::vector<uint8_t> b = {0x93, 'N', 'U', 'M', 'P', 'Y', static_cast<uint8_t>(version), 0};
  for (size_t k = 0; k < prefix - 8; ++k) b.push_back(static_cast<uint8_t>(h.size() >> (8 * k)));
  b.insert(b.end(), h.begin(), h.end());
  b.resize(b.size() + data_bytes);
  return b;
}

TEST(Npy, BadHeaders) {
  auto err = [](const std::vector<uint8_t>& b) { return error_of([&] { io::parse_npy(b, "x.npy"); }); };
  const std::string ok = "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }";
  ASSERT_EQ(err(handmade(ok, 48)), "");
  ASSERT_EQ(err(handmade(ok, 48, 2)), "");
  EXPECT_TRUE(
      contains(err(handmade(ok, 47)), "x.npy: shape (2, 3) of <f8 needs 48 data bytes, the array has 47"));
  EXPECT_TRUE(contains(err(handmade(ok, 49)), "needs 48 data bytes, the array has 49"));
  EXPECT_TRUE(contains(err({'N', 'U', 'M', 'P', 'Y'}), "not an .npy array"));
  std::vector<uint8_t> magic = handmade(ok, 48);
  magic[0] = 'X';
  EXPECT_TRUE(contains(err(magic), "not an .npy array"));
  std::vector<uint8_t> v9 = handmade(ok, 48);
  v9[6] = 9;
  EXPECT_TRUE(contains(err(v9), "unsupported .npy format version 9.0"));
  std::vector<uint8_t> longer = handmade(ok, 0);
  longer[8] = 0xff, longer[9] = 0xff;
  EXPECT_TRUE(contains(err(longer), "header length 65535 runs past the end"));
  std::vector<uint8_t> cut(magic.begin(), magic.begin() + 9);
  cut[0] = 0x93;
  EXPECT_TRUE(contains(err(cut), "not an .npy array"));
  const std::pair<std::string, std::string> bad[] = {
      {"{'descr': '<f8', 'fortran_order': False}", "it needs descr, fortran_order and shape"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), 'extra': 1}", "unknown key 'extra'"},
      {"{'descr': '<f8, 'fortran_order': False, 'shape': (2, 3)}", "expected '}'"},
      {"{'descr': '<f8', 'fortran_order': Maybe, 'shape': (2, 3)}", "expected True or False"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (2, -3)}",
       "shape entries must be non-negative integers"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (2 3)}", "expected ')'"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999999999999,)}", "shape entry overflows"},
      {"['descr', '<f8']", "expected '{'"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3) ", "expected '}'"},
      {"{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), 'descr", "unterminated string"},
  };
  for (const auto& [dict, what] : bad) {
    const std::string e = err(handmade(dict, 48));
    EXPECT_TRUE(contains(e, "x.npy: bad .npy header (" + what + ")")) << dict << " -> " << e;
  }
  const std::string huge =
      err(handmade("{'descr': '<f8', 'fortran_order': False, 'shape': (4611686018427387904, 4), }", 8));
  EXPECT_TRUE(contains(huge, "x.npy: shape (4611686018427387904, 4) is too large")) << huge;
}

// ---------------------------------------------------------------------------------------------------
// .npz

TEST(Npz, StoredDeflatedAndMixedEntries) {
  for (const std::string name : {"stored", "deflated", "mixed"}) {
    SCOPED_TRACE(name);
    const io::NpzFile z(fixtures("npy") + "/" + name + ".npz");
    std::set<std::string> keys(z.keys().begin(), z.keys().end());
    EXPECT_EQ(keys,
              name == "mixed" ? (std::set<std::string>{"a", "b"}) : (std::set<std::string>{"a", "b", "c"}));
    const io::NpyArray a = z.get("a"), b = z.get("b");
    EXPECT_EQ(a.origin, z.path() + ": key 'a'");
    EXPECT_EQ(a.values<double>()[7], 3.5);
    EXPECT_TRUE(b.fortran_order);
    EXPECT_EQ(b.values<int32_t>()[13], 13);
    EXPECT_FALSE(z.contains("README.txt"));
  }
}

TEST(Npz, Errors) {
  const std::string dir = fixtures("npy");
  const io::NpzFile z(dir + "/stored.npz");
  EXPECT_TRUE(contains(error_of([&] { z.get("posedirs"); }),
                       dir + "/stored.npz: key 'posedirs' is missing (the archive has: a, b, c)"));
  const io::NpzFile p(dir + "/pickled.npz");
  EXPECT_EQ(p.get("good").numel(), 24);
  EXPECT_TRUE(
      contains(error_of([&] { p.get("obj"); }), "pickled.npz: key 'obj': is a pickled Python object array"));
  const io::NpzFile c(dir + "/corrupt.npz");
  EXPECT_TRUE(contains(error_of([&] { c.get("a"); }), "corrupt.npz: key 'a': CRC mismatch"));
  EXPECT_TRUE(
      contains(error_of([&] { io::NpzFile(dir + "/not_a_zip.npz"); }), "not_a_zip.npz: not a zip archive"));
  EXPECT_TRUE(contains(error_of([&] { io::NpzFile(dir + "/none.npz"); }), "none.npz: no such file"));
}

// ---------------------------------------------------------------------------------------------------
// Closing a hand surface

// Watertight: every edge in exactly two faces, traversed in opposite directions.
geometry::EdgeReport edges_of(const HandMesh& h) {
  geometry::Mesh m;
  m.vertices.assign(3 * (h.vertices.size() + 1), 0.0f);
  m.faces = h.faces;
  return geometry::check_edges(m);
}

// An open box: the cube without its top (+z) face, i.e. one square opening.
const std::vector<int32_t> kOpenBox = {0, 2, 1, 0, 3, 2,  // bottom
                                       0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5,
                                       2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7};

TEST(CloseHandMesh, OneOpeningBecomesACappedClosedSurface) {
  const std::vector<int32_t> ids = {10, 11, 12, 13, 14, 15, 16, 17};
  std::vector<int32_t> faces;  // the box in body ids, plus a face outside the set
  for (int32_t i : kOpenBox) faces.push_back(ids[i]);
  faces.insert(faces.end(), {14, 15, 99});
  const HandMesh h = body::close_hand_mesh(faces, ids, "box");
  EXPECT_EQ(h.vertices, ids);
  EXPECT_EQ(h.rim, (std::vector<int32_t>{14, 17, 16, 15}));  // from the smallest rim vertex, in loop order
  ASSERT_EQ(h.faces.size(), kOpenBox.size() + 4 * 3);
  EXPECT_TRUE(std::equal(kOpenBox.begin(), kOpenBox.end(), h.faces.begin()));
  for (size_t f = kOpenBox.size(); f < h.faces.size(); f += 3) EXPECT_EQ(h.faces[f + 2], 8);  // the cap
  EXPECT_TRUE(edges_of(h).watertight()) << edges_of(h).str();
}

TEST(CloseHandMesh, UnusedSetVerticesAreDropped) {
  std::vector<int32_t> ids = {0, 1, 2, 3, 42, 4, 5, 6, 7};
  const HandMesh h = body::close_hand_mesh(kOpenBox, ids, "box");
  EXPECT_EQ(h.vertices, (std::vector<int32_t>{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_TRUE(edges_of(h).watertight());
}

TEST(CloseHandMesh, Errors) {
  const std::vector<int32_t> ids = {0, 1, 2, 3, 4, 5, 6, 7};
  // The box without top and bottom: two openings.
  const std::vector<int32_t> tube(kOpenBox.begin() + 6, kOpenBox.end());
  EXPECT_TRUE(contains(error_of([&] { body::close_hand_mesh(tube, ids, "tube"); }),
                       "tube: the hand surface must have one opening, the wrist, but its 8 boundary edges"));
  std::vector<int32_t> closed = kOpenBox;
  closed.insert(closed.end(), {4, 5, 6, 4, 6, 7});
  EXPECT_TRUE(contains(error_of([&] { body::close_hand_mesh(closed, ids, "cube"); }),
                       "cube: the hand surface has no wrist opening"));
  std::vector<int32_t> fin = kOpenBox;
  fin.insert(fin.end(), {0, 1, 6});  // a third face on edge (0, 1)
  EXPECT_TRUE(
      contains(error_of([&] { body::close_hand_mesh(fin, ids, "fin"); }), "fin: edge (0, 1) is in 3 faces"));
  EXPECT_TRUE(contains(error_of([&] {
                         body::close_hand_mesh(kOpenBox, {20, 21, 22}, "far");
                       }),
                       "far: no body face lies inside the hand vertex set"));
  EXPECT_TRUE(contains(error_of([&] {
                         body::close_hand_mesh(kOpenBox, {0, 1, 1}, "dup");
                       }),
                       "repeats a vertex"));
  // Two boxes sharing vertex 0's corner position would be two openings meeting at one vertex.
  std::vector<int32_t> two = kOpenBox, ids2 = ids;
  for (int32_t i : kOpenBox) two.push_back(i == 4 ? 4 : i + 8);
  for (int32_t i = 8; i < 16; ++i) ids2.push_back(i);
  EXPECT_TRUE(contains(error_of([&] { body::close_hand_mesh(two, ids2, "pinched"); }),
                       "pinched: the wrist opening touches itself at vertex 4"));
}

// ---------------------------------------------------------------------------------------------------
// The loader on a random model in the real SMPL-X layout

body::SmplxPaths paths_in(const std::string& dir) {
  return {dir + "/model.npz", dir + "/hand_ids.json", dir + "/segmentation.json", dir + "/anchors.json"};
}

json read_json(const std::string& path) {
  return json::parse(read_text(path));
}

const BodyModel& unsimplified() {
  static const BodyModel m = body::load_smplx(paths_in(fixtures("model")), {.hand_faces = 0});
  return m;
}

TEST(SmplxLoader, RestMeshJointsAndFrame) {
  const std::string dir = fixtures("model");
  const BodyModel& m = unsimplified();
  const io::NpzFile z(dir + "/model.npz");
  const std::vector<double> vt = z.get("v_template").values<double>(),
                            jr = z.get("J_regressor").values<double>();
  const int64_t nv = static_cast<int64_t>(vt.size() / 3);
  ASSERT_EQ(m.num_vertices(), nv);
  EXPECT_EQ(m.name, dir + "/model.npz");
  EXPECT_EQ(m.faces, z.get("f").values<int32_t>());
  EXPECT_EQ(m.source_rotation, body::kSmplxToBody);
  // (x, y, z) -> (-x, z, y): Y up facing +z becomes Z up facing +y.
  for (int64_t v = 0; v < nv; ++v) {
    EXPECT_FLOAT_EQ(m.rest_vertices[3 * v], static_cast<float>(-vt[3 * v]));
    EXPECT_FLOAT_EQ(m.rest_vertices[3 * v + 1], static_cast<float>(vt[3 * v + 2]));
    EXPECT_FLOAT_EQ(m.rest_vertices[3 * v + 2], static_cast<float>(vt[3 * v + 1]));
  }
  // Joints 0-21 and 25-54 of J_regressor . v_template.
  for (int j = 0; j < body::kJoints; ++j) {
    const int s = j < 22 ? j : j + 3;
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (int64_t v = 0; v < nv; ++v)
      p += jr[s * nv + v] * Eigen::Vector3d(vt[3 * v], vt[3 * v + 1], vt[3 * v + 2]);
    EXPECT_NEAR(m.rest_joints[3 * j], -p.x(), 1e-6) << j;
    EXPECT_NEAR(m.rest_joints[3 * j + 1], p.z(), 1e-6) << j;
    EXPECT_NEAR(m.rest_joints[3 * j + 2], p.y(), 1e-6) << j;
  }
}

TEST(SmplxLoader, SkinWeightsMergeJawAndEyesIntoTheHead) {
  const BodyModel& m = unsimplified();
  const std::vector<double> w = io::NpzFile(fixtures("model") + "/model.npz").get("weights").values<double>();
  int merged = 0;
  for (int64_t v = 0; v < m.num_vertices(); ++v) {
    std::array<double, body::kJoints> ours{};
    for (int32_t k = m.skin_offsets[v]; k < m.skin_offsets[v + 1]; ++k) {
      EXPECT_GT(m.skin_weights[k], 0.0f);
      ours[m.skin_joints[k]] += m.skin_weights[k];
    }
    const double* row = &w[v * 55];
    merged += row[22] + row[23] + row[24] > 0;
    for (int j = 0; j < body::kJoints; ++j) {
      const double want = j == body::kHead ? row[15] + row[22] + row[23] + row[24] : row[j < 22 ? j : j + 3];
      EXPECT_NEAR(ours[j], want, 1e-7) << v << " " << j;
    }
  }
  EXPECT_GT(merged, 100);  // the fixture does use the jaw and eyes
}

TEST(SmplxLoader, PoseDirsAreSmplxsInTheBodyFrame) {
  // For a local rotation R' in the body frame, the offset must be C times SMPL-X's offset for the
  // same rotation in SMPL-X's frame, R = C^T R' C, through the joint's own 9-block of posedirs.
  const BodyModel& m = unsimplified();
  const std::vector<double> pd =
      io::NpzFile(fixtures("model") + "/model.npz").get("posedirs").values<double>();
  ASSERT_TRUE(m.has_pose_dirs());
  Eigen::Matrix3d C;
  for (int k = 0; k < 9; ++k) C(k / 3, k % 3) = body::kSmplxToBody[k];
  const Eigen::Matrix3d Rb = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Matrix3d Rs = C.transpose() * Rb * C;
  for (int64_t v : {0, 5, 777, 1000, 1765})
    for (int j : {1, 15, 21, 22, 36, 37, 51}) {
      const int s = j < 22 ? j : j + 3;
      Eigen::Vector3d ours = Eigen::Vector3d::Zero(), theirs = Eigen::Vector3d::Zero();
      for (int a = 0; a < 3; ++a)
        for (int e = 0; e < 9; ++e) {
          const Eigen::Matrix3d Db = Rb - Eigen::Matrix3d::Identity(), Ds = Rs - Eigen::Matrix3d::Identity();
          ours[a] += m.pose_dirs[(v * 3 + a) * 51 * 9 + (j - 1) * 9 + e] * Db(e / 3, e % 3);
          theirs[a] += pd[(v * 3 + a) * 486 + (s - 1) * 9 + e] * Ds(e / 3, e % 3);
        }
      EXPECT_LT((ours - C * theirs).norm(), 1e-6 * (1 + theirs.norm())) << v << " " << j;
    }
}

TEST(SmplxLoader, AnchorsAreManoIndicesIntoTheHandIds) {
  const std::string dir = fixtures("model");
  const BodyModel& m = unsimplified();
  const json ids = read_json(dir + "/hand_ids.json"), anchors = read_json(dir + "/anchors.json");
  for (int h = 0; h < 2; ++h)
    for (int k = 0; k < body::kAnchorsPerHand; ++k)
      EXPECT_EQ(m.anchors[h * 30 + k],
                ids[h == 0 ? "left_hand" : "right_hand"][anchors["anchor_indices"][k].get<int>()].get<int>());
}

TEST(SmplxLoader, TheReferencesAnchorFileLoads) {
  // The MIT-licensed copy of the reference's mano_contact_anchors_data.json, where the machine has it.
  body::SmplxPaths p = paths_in(fixtures("model"));
  p.anchors = "/work/shared/data/mano_contact_anchors_data.json";
  if (!fs::exists(p.anchors)) GTEST_SKIP() << p.anchors << " is not on this machine";
  const json ids = read_json(p.hand_ids);
  const BodyModel m = body::load_smplx(p, {.hand_faces = 0});
  EXPECT_EQ(m.anchors[0], ids["left_hand"][48].get<int>());
  EXPECT_EQ(m.anchors[59], ids["right_hand"][770].get<int>());
}

TEST(SmplxLoader, PartsFromTheSegmentation) {
  const BodyModel& m = unsimplified();
  const json seg = read_json(fixtures("model") + "/segmentation.json");
  auto sorted = [&](std::initializer_list<const char*> names) {
    std::set<int32_t> s;
    for (const char* n : names)
      for (const auto& v : seg[n]) s.insert(v.get<int32_t>());
    return std::vector<int32_t>(s.begin(), s.end());
  };
  EXPECT_EQ(m.parts.at(body::Part::LeftHand), sorted({"leftHand", "leftHandIndex1"}));
  EXPECT_EQ(m.parts.at(body::Part::RightHand), sorted({"rightHand", "rightHandIndex1"}));
  EXPECT_EQ(m.parts.at(body::Part::LeftHand).size(), 778u);
  for (body::Part p :
       {body::Part::LeftForeArm, body::Part::RightForeArm, body::Part::LeftArm, body::Part::RightArm,
        body::Part::Hips, body::Part::Spine, body::Part::Spine1, body::Part::Spine2})
    EXPECT_EQ(m.parts.at(p), sorted({body::part_name(p)})) << body::part_name(p);
}

// The hand's closed surface with its cap placed at the rim mean, in body coordinates.
geometry::Mesh hand_surface(const BodyModel& m, const HandMesh& h) {
  geometry::Mesh s;
  for (int32_t v : h.vertices)
    s.vertices.insert(s.vertices.end(), &m.rest_vertices[3 * v], &m.rest_vertices[3 * v + 3]);
  Eigen::Vector3d cap = Eigen::Vector3d::Zero();
  for (int32_t v : h.rim) cap += Eigen::Vector3f(&m.rest_vertices[3 * v]).cast<double>() / h.rim.size();
  s.vertices.insert(s.vertices.end(), {float(cap.x()), float(cap.y()), float(cap.z())});
  s.faces = h.faces;
  return s;
}

TEST(SmplxLoader, HandMeshesAreClosedAtTheWrist) {
  const BodyModel& m = unsimplified();
  const json seg = read_json(fixtures("model") + "/segmentation.json");
  for (int h = 0; h < 2; ++h) {
    const HandMesh& hm = m.hands[h];
    EXPECT_EQ(hm.vertices, m.parts.at(h == 0 ? body::Part::LeftHand : body::Part::RightHand));
    // 37 rings of 21 and a fingertip: 36 * 42 + 21 faces, closed by 21 cap faces.
    EXPECT_EQ(hm.faces.size(), 3u * (36 * 42 + 21 + 21));
    // The rim is the wrist ring: the hand's vertices the forearm shares.
    std::set<int32_t> fore;
    for (const auto& v : seg[h == 0 ? "leftForeArm" : "rightForeArm"]) fore.insert(v.get<int32_t>());
    std::vector<int32_t> bracelet;
    for (int32_t v : hm.vertices)
      if (fore.count(v)) bracelet.push_back(v);
    std::vector<int32_t> rim = hm.rim;
    std::sort(rim.begin(), rim.end());
    EXPECT_EQ(rim, bracelet);
    EXPECT_EQ(rim.size(), 21u);
    const geometry::Mesh s = hand_surface(m, hm);
    EXPECT_TRUE(geometry::check_edges(s).watertight()) << geometry::check_edges(s).str();
    EXPECT_GT(geometry::signed_volume(s), 0.0);  // outward, as the body's faces
  }
}

TEST(SmplxLoader, ManoHandSetGivesTheSameSurface) {
  const BodyModel mano = body::load_smplx(paths_in(fixtures("model")),
                                          {.hand_faces = 0, .hand_source = body::HandMeshSource::Mano});
  auto faces_in_body_ids = [](const HandMesh& h) {
    std::multiset<std::array<int32_t, 3>> out;
    for (size_t f = 0; f < h.faces.size(); f += 3) {
      std::array<int32_t, 3> t;
      for (int k = 0; k < 3; ++k)
        t[k] = h.faces[f + k] == int32_t(h.vertices.size()) ? -1 : h.vertices[h.faces[f + k]];
      std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
      out.insert(t);
    }
    return out;
  };
  for (int h = 0; h < 2; ++h) {
    EXPECT_NE(mano.hands[h].vertices, unsimplified().hands[h].vertices);  // MANO order, not sorted
    EXPECT_EQ(faces_in_body_ids(mano.hands[h]), faces_in_body_ids(unsimplified().hands[h]));
  }
}

TEST(SmplxLoader, SimplifiedHandsKeepOriginalVerticesAndStayClosed) {
  for (int target : {1100, 600}) {
    const BodyModel m = body::load_smplx(paths_in(fixtures("model")), {.hand_faces = target});
    for (int h = 0; h < 2; ++h) {
      SCOPED_TRACE(std::to_string(target) + (h ? " right" : " left"));
      const HandMesh& s = m.hands[h];
      const HandMesh& full = unsimplified().hands[h];
      EXPECT_LE(s.faces.size(), 3u * target);
      EXPECT_GE(s.faces.size(), 3u * target * 9 / 10);
      EXPECT_EQ(s.rim, full.rim);
      EXPECT_TRUE(std::is_sorted(s.vertices.begin(), s.vertices.end()));
      EXPECT_TRUE(
          std::includes(full.vertices.begin(), full.vertices.end(), s.vertices.begin(), s.vertices.end()));
      std::vector<int> used(s.vertices.size() + 1);
      for (int32_t i : s.faces) used.at(i) = 1;
      EXPECT_EQ(std::count(used.begin(), used.end() - 1, 0), 0);  // every kept vertex is in a face
      const geometry::Mesh surf = hand_surface(m, s);
      EXPECT_TRUE(geometry::check_edges(surf).watertight()) << geometry::check_edges(surf).str();
      EXPECT_GT(geometry::signed_volume(surf), 0.0);
    }
  }
}

TEST(SmplxLoader, HandIdsFromThePickleConverter) {
  const std::string dir = fixtures("model"), out = scratch() + "/converted_hand_ids.json";
  fs::remove(out);
  run_python(std::string(HOIDINI_SOURCE_DIR) + "/scripts/smplx_pickles_to_json.py",
             dir + "/hand_ids.pkl " + out);
  body::SmplxPaths p = paths_in(dir);
  p.hand_ids = out;
  EXPECT_EQ(body::load_smplx(p, {.hand_faces = 0}).anchors, unsimplified().anchors);
}

// ---------------------------------------------------------------------------------------------------
// Loader errors: one line naming the file and the key

TEST(SmplxLoader, NpzErrorsNameFileAndKey) {
  const std::string dir = fixtures("broken");
  const std::pair<std::string, std::string> cases[] = {
      {"missing_posedirs", "missing_posedirs.npz: key 'posedirs' is missing (the archive has: "},
      {"posedirs_shape", "posedirs_shape.npz: key 'posedirs' has shape (120, 486); expected (40, 3, 486)"},
      {"weights_pickled", "weights_pickled.npz: key 'weights': is a pickled Python object array"},
      {"f_out_of_range", "f_out_of_range.npz: key 'f': vertex id 40 is out of range [0, 40)"},
      {"f_floating", "f_floating.npz: key 'f' holds <f8; expected integer vertex ids"},
      {"kintree_parent",
       "kintree_parent.npz: key 'kintree_table': joint 13 has parent 12; the SMPL-X tree has 9"},
      {"weights_sum", "weights_sum.npz: key 'weights': the weights of vertex 5 sum to 1.1, not 1"},
      {"weights_negative", "weights_negative.npz: key 'weights': vertex 3 has a negative weight for joint 0"},
      {"jreg_shape", "jreg_shape.npz: key 'J_regressor' has shape (52, 40); expected (55, 40) (dense)"},
      {"v_template_shape", "v_template_shape.npz: key 'v_template' has shape (40, 2); expected (V, 3)"},
  };
  const body::SmplxPaths good = paths_in(fixtures("model"));
  for (const auto& [name, want] : cases) {
    body::SmplxPaths p = good;
    p.model = dir + "/" + name + ".npz";
    const std::string e = error_of([&] { body::load_smplx(p); });
    EXPECT_TRUE(contains(e, want)) << name << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  body::SmplxPaths p = good;
  p.model = dir + "/none.npz";
  EXPECT_TRUE(contains(error_of([&] { body::load_smplx(p); }), "none.npz: no such file"));
  EXPECT_TRUE(
      contains(error_of([&] { body::load_smplx(good, {.hand_faces = -1}); }), "hand_faces must be >= 0"));
}

// Loads the valid model with one JSON file replaced by `text`; returns the error.
std::string json_error(const std::string& which, const std::string& text) {
  const std::string dir = fixtures("model");
  body::SmplxPaths p = paths_in(dir);
  const std::string path = scratch() + "/edited_" + which + ".json";
  write_text(path, text);
  (which == "hand_ids" ? p.hand_ids : which == "anchors" ? p.anchors : p.segmentation) = path;
  return error_of([&] { body::load_smplx(p, {.hand_faces = 0}); });
}

TEST(SmplxLoader, JsonErrorsNameFileAndKey) {
  const std::string dir = fixtures("model");
  const json ids = read_json(dir + "/hand_ids.json"), anchors = read_json(dir + "/anchors.json"),
             seg = read_json(dir + "/segmentation.json");
  const int64_t nv = unsimplified().num_vertices();
  const std::string nv_str = std::to_string(nv);
  auto edit = [](json j, const std::function<void(json&)>& f) {
    f(j);
    return j.dump();
  };
  const std::tuple<std::string, std::string, std::string> cases[] = {
      {"hand_ids", "{\"left_hand\": [1, 2", "edited_hand_ids.json: invalid JSON"},
      {"hand_ids", "[1, 2]", "edited_hand_ids.json: expected a JSON object"},
      {"hand_ids", edit(ids, [](json& j) { j.erase("right_hand"); }),
       "edited_hand_ids.json: key 'right_hand' is missing"},
      {"hand_ids", edit(ids, [](json& j) { j["left_hand"].erase(0); }),
       "edited_hand_ids.json: key 'left_hand' has 777 ids; expected the 778 MANO vertices"},
      {"hand_ids", edit(ids, [&](json& j) { j["left_hand"][3] = nv; }),
       "edited_hand_ids.json: key 'left_hand': id " + nv_str + " is out of range [0, " + nv_str + ")"},
      {"hand_ids", edit(ids, [](json& j) { j["right_hand"][3] = j["right_hand"][4]; }),
       "edited_hand_ids.json: key 'right_hand': id "},
      {"hand_ids", edit(ids, [](json& j) { j["left_hand"][0] = 1.5; }),
       "edited_hand_ids.json: key 'left_hand' must be an array of integers"},
      {"anchors", edit(anchors, [](json& j) { j["anchor_indices"].erase(0); }),
       "edited_anchors.json: key 'anchor_indices' has 29 entries; expected 30"},
      {"anchors", edit(anchors, [](json& j) { j["anchor_indices"][2] = 778; }),
       "edited_anchors.json: key 'anchor_indices': id 778 is out of range [0, 778)"},
      {"anchors", edit(anchors, [](json& j) { j.erase("anchor_indices"); }),
       "edited_anchors.json: key 'anchor_indices' is missing"},
      {"segmentation", edit(seg, [](json& j) { j.erase("spine2"); }),
       "edited_segmentation.json: key 'spine2' is missing"},
      {"segmentation", edit(seg, [](json& j) { j["hips"] = "all"; }),
       "edited_segmentation.json: key 'hips' must be an array of integers"},
      {"segmentation", edit(seg, [](json& j) { j["leftHandIndex1"].push_back(-1); }),
       "edited_segmentation.json: key 'leftHandIndex1': id -1 is out of range"},
      // A fingertip vertex missing from the set punches a second hole into the hand.
      {"segmentation", edit(seg, [](json& j) { j["leftHandIndex1"].erase(0); }),
       "edited_segmentation.json: left hand mesh: the hand surface must have one opening, the wrist"},
  };
  for (const auto& [which, text, want] : cases) {
    const std::string e = json_error(which, text);
    EXPECT_TRUE(contains(e, want)) << which << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  EXPECT_TRUE(
      contains(json_error("hand_ids", edit(ids, [](json& j) { j["right_hand"][3] = j["right_hand"][4]; })),
               " appears twice"));
  body::SmplxPaths p = paths_in(dir);
  p.anchors = dir + "/none.json";
  EXPECT_TRUE(contains(error_of([&] { body::load_smplx(p); }), "none.json: cannot open"));
}

}  // namespace
}  // namespace hoidini::test
