// Mesh loading through assimp (every supported format, written here as small files), the errors
// (unknown format, unreadable, empty, non-finite, over the limits, implausible sizes), the unit
// detection, a textured OBJ's appearance, and the writer's round trip.
#include <gtest/gtest.h>

#include "support/errors.h"

#include <cstdint>
#include <cstring>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "geometry/mesh_io.h"
#include "geometry/topology.h"
#include "support/meshes.h"
#include "support/textured_box.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

using geometry::LoadedMesh;
using geometry::MeshLoadOptions;
using geometry::Units;

std::string write_file(const std::string& name, const std::string& bytes) {
  const std::string path = work_dir("geometry_io") + "/" + name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

// The cube [-h, h]^3 in each text format, with quads where the format allows them.
std::string cube_obj(double h) {
  std::string s = "mtllib missing.mtl\nusemtl nothing\n";
  for (int i = 0; i < 8; ++i)
    s += "v " + std::to_string((i & 1) ? h : -h) + " " + std::to_string((i & 2) ? h : -h) + " " +
         std::to_string((i & 4) ? h : -h) + "\n";
  s += "vt 0 0\nvn 0 0 1\n";
  // Quads with texture and normal indices, so that assimp splits vertices the loader must weld.
  for (const char* f : {"1 3 4 2", "5 6 8 7", "1 2 6 5", "3 7 8 4", "1 5 7 3", "2 4 8 6"}) {
    s += "f";
    for (const char* c = f; *c; ++c)
      if (*c != ' ') s += std::string(" ") + *c + "/1/1";
    s += "\n";
  }
  return s;
}

std::string cube_ply(double h) {
  std::string s =
      "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 6\nproperty list uchar int vertex_indices\nend_header\n";
  for (int i = 0; i < 8; ++i)
    s += std::to_string((i & 1) ? h : -h) + " " + std::to_string((i & 2) ? h : -h) + " " +
         std::to_string((i & 4) ? h : -h) + "\n";
  s += "4 0 2 3 1\n4 4 5 7 6\n4 0 1 5 4\n4 2 6 7 3\n4 0 4 6 2\n4 1 3 7 5\n";
  return s;
}

std::string cube_off(double h) {
  std::string s = "OFF\n8 6 0\n";
  for (int i = 0; i < 8; ++i)
    s += std::to_string((i & 1) ? h : -h) + " " + std::to_string((i & 2) ? h : -h) + " " +
         std::to_string((i & 4) ? h : -h) + "\n";
  s += "4 0 2 3 1\n4 4 5 7 6\n4 0 1 5 4\n4 2 6 7 3\n4 0 4 6 2\n4 1 3 7 5\n";
  return s;
}

// STL stores a vertex per corner: the loader has to weld them back to 8.
std::string cube_stl_ascii(float h) {
  const geometry::Mesh m = cube_mesh(h);
  std::string s = "solid cube\n";
  for (int64_t f = 0; f < m.num_faces(); ++f) {
    s += "facet normal 0 0 0\nouter loop\n";
    for (int k = 0; k < 3; ++k) {
      const float* p = m.vertex(m.face(f)[k]);
      s += "vertex " + std::to_string(p[0]) + " " + std::to_string(p[1]) + " " + std::to_string(p[2]) + "\n";
    }
    s += "endloop\nendfacet\n";
  }
  return s + "endsolid cube\n";
}

template <class T>
void put(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof v);
}

std::string cube_stl_binary(float h) {
  const geometry::Mesh m = cube_mesh(h);
  std::string s(80, ' ');
  put<uint32_t>(s, static_cast<uint32_t>(m.num_faces()));
  for (int64_t f = 0; f < m.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) put<float>(s, 0.0f);
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) put<float>(s, m.vertex(m.face(f)[k])[d]);
    put<uint16_t>(s, 0);
  }
  return s;
}

// glTF: one cube mesh used by three nodes, the third a child of the second, a material whose
// texture file does not exist. glTF is Y up; the loader turns it to Z up.
std::string cube_buffer(float h) {
  const geometry::Mesh m = cube_mesh(h);
  std::string b;
  for (float x : m.vertices) put<float>(b, x);
  for (int32_t i : m.faces) put<uint16_t>(b, static_cast<uint16_t>(i));
  return b;  // 96 + 72 bytes, a multiple of 4
}

std::string gltf_json(float h, const std::string& buffer_uri) {
  const std::string hs = std::to_string(h);
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0,1]}],)"
         R"("nodes":[{"mesh":0,"translation":[0.2,0,0]},{"mesh":0,"translation":[-0.2,0,0],"children":[2]},)"
         R"({"mesh":0,"translation":[0,0.3,0]}],)"
         R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"material":0}]}],)"
         R"("materials":[{"pbrMetallicRoughness":{"baseColorTexture":{"index":0}}}],)"
         R"("textures":[{"source":0}],"images":[{"uri":"missing.png"}],)"
         R"("buffers":[{"byteLength":168)" +
         buffer_uri +
         R"(}],"bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":96},)"
         R"({"buffer":0,"byteOffset":96,"byteLength":72}],)"
         R"("accessors":[{"bufferView":0,"componentType":5126,"count":8,"type":"VEC3","min":[-)" +
         hs + ",-" + hs + ",-" + hs + "],\"max\":[" + hs + "," + hs + "," + hs +
         R"(]},{"bufferView":1,"componentType":5123,"count":36,"type":"SCALAR"}]})";
}

std::string base64(const std::string& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < in.size(); i += 3) {
    uint32_t v = static_cast<uint8_t>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<uint8_t>(in[i + 1]) << 8;
    if (i + 2 < in.size()) v |= static_cast<uint8_t>(in[i + 2]);
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += i + 1 < in.size() ? t[(v >> 6) & 63] : '=';
    out += i + 2 < in.size() ? t[v & 63] : '=';
  }
  return out;
}

std::string cube_gltf(float h) {
  return gltf_json(h, R"(,"uri":"data:application/octet-stream;base64,)" + base64(cube_buffer(h)) + "\"");
}

std::string cube_glb(float h) {
  std::string json = gltf_json(h, "");
  while (json.size() % 4) json += ' ';
  const std::string bin = cube_buffer(h);
  std::string s = "glTF";
  put<uint32_t>(s, 2);
  put<uint32_t>(s, static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  put<uint32_t>(s, static_cast<uint32_t>(json.size()));
  s += "JSON" + json;
  put<uint32_t>(s, static_cast<uint32_t>(bin.size()));
  s += std::string("BIN\0", 4) + bin;
  return s;
}

void expect_cube(const LoadedMesh& r, double h, const std::string& format) {
  EXPECT_EQ(r.format, format);
  EXPECT_EQ(r.mesh.num_vertices(), 8) << format;
  EXPECT_EQ(r.mesh.num_faces(), 12) << format;
  EXPECT_TRUE(geometry::check_edges(r.mesh).watertight())
      << format << ": " << geometry::check_edges(r.mesh).str();
  EXPECT_NEAR(geometry::signed_volume(r.mesh), 8 * h * h * h, 1e-6 * h * h * h) << format;
  const geometry::Bounds b = geometry::bounds(r.mesh);
  EXPECT_NEAR(b.hi[0], h, 1e-6) << format;
  EXPECT_NEAR(b.lo[2], -h, 1e-6) << format;
  EXPECT_EQ(r.units, Units::Metres);
  EXPECT_EQ(r.units_note, "");
}

TEST(GeometryIo, LoadsEveryTextFormat) {
  expect_cube(geometry::load_mesh(write_file("cube.obj", cube_obj(0.05))), 0.05, "obj");
  expect_cube(geometry::load_mesh(write_file("cube.ply", cube_ply(0.05))), 0.05, "ply");
  expect_cube(geometry::load_mesh(write_file("cube.off", cube_off(0.05))), 0.05, "off");
  expect_cube(geometry::load_mesh(write_file("cube.stl", cube_stl_ascii(0.05f))), 0.05, "stl");
  expect_cube(geometry::load_mesh(write_file("CUBE_BIN.STL", cube_stl_binary(0.05f))), 0.05, "stl");
}

void expect_three_cubes(const LoadedMesh& r, const std::string& format) {
  EXPECT_EQ(r.format, format);
  EXPECT_EQ(r.source_meshes, 3);
  EXPECT_EQ(r.mesh.num_vertices(), 24);
  EXPECT_EQ(r.mesh.num_faces(), 36);
  EXPECT_TRUE(r.converted_y_up);
  EXPECT_TRUE(geometry::check_edges(r.mesh).watertight());
  EXPECT_NEAR(geometry::signed_volume(r.mesh), 3 * 0.001, 1e-8);
  // Node translations (0.2, 0, 0), (-0.2, 0, 0) and, as a child of the second, (-0.2, 0.3, 0) in
  // glTF's Y up: glTF y becomes our z.
  const geometry::Bounds b = geometry::bounds(r.mesh);
  EXPECT_NEAR(b.lo[0], -0.25, 1e-6);
  EXPECT_NEAR(b.hi[0], 0.25, 1e-6);
  EXPECT_NEAR(b.lo[1], -0.05, 1e-6);
  EXPECT_NEAR(b.hi[1], 0.05, 1e-6);
  EXPECT_NEAR(b.lo[2], -0.05, 1e-6);
  EXPECT_NEAR(b.hi[2], 0.35, 1e-6);
}

TEST(GeometryIo, LoadsGltfAndGlbWithNodeTransforms) {
  expect_three_cubes(geometry::load_mesh(write_file("cubes.gltf", cube_gltf(0.05f))), "gltf");
  expect_three_cubes(geometry::load_mesh(write_file("cubes.glb", cube_glb(0.05f))), "glb");
  MeshLoadOptions keep;
  keep.gltf_to_z_up = false;
  const LoadedMesh y_up = geometry::load_mesh(write_file("cubes_y.glb", cube_glb(0.05f)), keep);
  EXPECT_FALSE(y_up.converted_y_up);
  EXPECT_NEAR(geometry::bounds(y_up.mesh).hi[1], 0.35, 1e-6);
}

TEST(GeometryIo, LoadsFromMemory) {
  const std::string glb = cube_glb(0.05f);
  expect_three_cubes(geometry::load_mesh_from_memory(glb.data(), glb.size(), "glb"), "glb");
  const std::string obj = cube_obj(0.05);
  expect_cube(geometry::load_mesh_from_memory(obj.data(), obj.size(), "obj"), 0.05, "obj");
  EXPECT_TRUE(contains(error_of([&] { geometry::load_mesh_from_memory(obj.data(), 0, "obj"); }), "empty"));
  EXPECT_TRUE(contains(error_of([&] { geometry::load_mesh_from_memory(obj.data(), obj.size(), "fbx"); }),
                       "unknown mesh format 'fbx'"));
}

TEST(GeometryIo, UnknownMissingAndGarbageFiles) {
  const std::string unknown = error_of([] { geometry::load_mesh(write_file("cube.xyz", cube_obj(0.05))); });
  EXPECT_TRUE(contains(unknown, "unknown mesh format 'xyz'")) << unknown;
  EXPECT_TRUE(contains(unknown, "supported: obj, ply, stl, off, gltf, glb")) << unknown;

  const std::string missing = error_of([] { geometry::load_mesh(work_dir("geometry_io") + "/absent.obj"); });
  EXPECT_TRUE(contains(missing, "absent.obj': cannot read")) << missing;

  std::string noise;
  for (int i = 0; i < 4096; ++i) noise += static_cast<char>((i * 7919 + 13) % 251);
  for (const char* name : {"noise.ply", "noise.glb", "noise.stl", "noise.off", "noise.gltf", "noise.obj"}) {
    const std::string e = error_of([&] { geometry::load_mesh(write_file(name, noise)); });
    EXPECT_TRUE(contains(e, name)) << name << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;  // one line
  }
}

TEST(GeometryIo, EmptyAndFacelessFiles) {
  const std::string empty = error_of([] { geometry::load_mesh(write_file("empty.obj", "")); });
  EXPECT_FALSE(empty.empty());
  EXPECT_TRUE(contains(empty, "empty.obj")) << empty;
  const std::string points =
      error_of([] { geometry::load_mesh(write_file("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n")); });
  EXPECT_TRUE(contains(points, "no triangles") || contains(points, "cannot read")) << points;
  const std::string degenerate =
      error_of([] { geometry::load_mesh(write_file("flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n")); });
  EXPECT_TRUE(contains(degenerate, "no surface (all 1 faces have zero area)")) << degenerate;
  const std::string collapsed = error_of(
      [] { geometry::load_mesh(write_file("collapsed.obj", "v 0 0 0\nv 0 0 0\nv 1 0 0\nf 1 2 3\n")); });
  EXPECT_TRUE(contains(collapsed, "no triangles (1 meshes, 1 degenerate faces)") ||
              contains(collapsed, "cannot read"))
      << collapsed;
}

TEST(GeometryIo, NonFiniteCoordinates) {
  std::string ply = cube_ply(0.05);
  const size_t first = ply.find("end_header\n") + 11;  // the first vertex's line
  ply.replace(first, ply.find('\n', first) - first, "nan -0.05 -0.05");
  const std::string e = error_of([&] { geometry::load_mesh(write_file("nan.ply", ply)); });
  EXPECT_TRUE(contains(e, "non-finite vertex coordinate")) << e;
}

TEST(GeometryIo, Limits) {
  MeshLoadOptions o;
  o.limits.max_faces = 5;
  std::string e = error_of([&] { geometry::load_mesh(write_file("cube_lim.obj", cube_obj(0.05)), o); });
  EXPECT_TRUE(contains(e, "12 faces, over the limit of 5")) << e;
  o = {};
  o.limits.max_vertices = 6;
  e = error_of([&] { geometry::load_mesh(write_file("cube_lim.stl", cube_stl_binary(0.05f)), o); });
  EXPECT_TRUE(contains(e, "8 vertices, over the limit of 6")) << e;
  o = {};
  o.limits.max_file_bytes = 100;
  e = error_of([&] { geometry::load_mesh(write_file("cube_big.obj", cube_obj(0.05)), o); });
  EXPECT_TRUE(contains(e, "bytes, over the limit of 100")) << e;
}

TEST(GeometryIo, DetectsMillimetresAndCentimetres) {
  // A 50 mm cube in millimetres (diagonal 86.6: implausible in metres, plausible x 0.001).
  LoadedMesh mm = geometry::load_mesh(write_file("cube_mm.obj", cube_obj(25)));
  EXPECT_EQ(mm.units, Units::Millimetres);
  EXPECT_DOUBLE_EQ(mm.scale, 0.001);
  EXPECT_TRUE(contains(mm.units_note, "read as millimetres")) << mm.units_note;
  EXPECT_NEAR(geometry::bounds(mm.mesh).hi[0], 0.025, 1e-7);
  // A 10 cm cube in centimetres (diagonal 17.3: x 0.001 would be 17 mm, under 2 cm).
  LoadedMesh cm = geometry::load_mesh(write_file("cube_cm.ply", cube_ply(5)));
  EXPECT_EQ(cm.units, Units::Centimetres);
  EXPECT_TRUE(contains(cm.units_note, "read as centimetres")) << cm.units_note;
  EXPECT_NEAR(geometry::bounds(cm.mesh).hi[0], 0.05, 1e-7);
  // An explicit unit wins.
  MeshLoadOptions o;
  o.units = Units::Centimetres;
  LoadedMesh forced = geometry::load_mesh(write_file("cube_mm2.obj", cube_obj(25)), o);
  EXPECT_EQ(forced.units, Units::Centimetres);
  EXPECT_EQ(forced.units_note, "");
  EXPECT_NEAR(geometry::bounds(forced.mesh).hi[0], 0.25, 1e-6);
  // A 1.2 m box is large but plausible in metres: kept.
  EXPECT_EQ(geometry::load_mesh(write_file("cube_m.off", cube_off(0.35))).units, Units::Metres);
}

TEST(GeometryIo, ImplausibleSizes) {
  std::string e = error_of([] { geometry::load_mesh(write_file("tiny.obj", cube_obj(0.002))); });
  EXPECT_TRUE(contains(e, "too small for a hand-held object")) << e;
  EXPECT_TRUE(contains(e, "0.0069282")) << e;  // names the diagonal
  e = error_of([] { geometry::load_mesh(write_file("huge.obj", cube_obj(3000))); });
  EXPECT_TRUE(contains(e, "10392.3 is implausible for a hand-held object")) << e;
  MeshLoadOptions o;
  o.units = Units::Metres;
  e = error_of([&] { geometry::load_mesh(write_file("cube_mm3.obj", cube_obj(25)), o); });
  EXPECT_TRUE(contains(e, "(as metres) is implausible")) << e;
}

TEST(GeometryIo, WriteRoundTrips) {
  geometry::Mesh m = icosphere(0.05f, 2);
  geometry::translate(m, {0.01, -0.02, 0.05});
  for (const char* ext : {"ply", "obj"}) {
    const std::string path = work_dir("geometry_io") + "/round." + ext;
    geometry::write_mesh(m, path);
    const LoadedMesh r = geometry::load_mesh(path);
    ASSERT_EQ(r.mesh.num_vertices(), m.num_vertices()) << ext;
    ASSERT_EQ(r.mesh.num_faces(), m.num_faces()) << ext;
    // Same surface: same volume and bounds, exactly representable coordinates come back exactly.
    EXPECT_DOUBLE_EQ(geometry::signed_volume(r.mesh), geometry::signed_volume(m)) << ext;
    EXPECT_EQ(geometry::bounds(r.mesh).lo, geometry::bounds(m).lo) << ext;
    EXPECT_EQ(geometry::bounds(r.mesh).hi, geometry::bounds(m).hi) << ext;
  }
  // The writer is deterministic to the byte.
  const std::string a = work_dir("geometry_io") + "/a.ply", b = work_dir("geometry_io") + "/b.ply";
  geometry::write_mesh(m, a);
  geometry::write_mesh(m, b);
  std::ifstream fa(a, std::ios::binary), fb(b, std::ios::binary);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(fa), {}),
            std::string(std::istreambuf_iterator<char>(fb), {}));
  EXPECT_TRUE(contains(error_of([&] { geometry::write_mesh(m, work_dir("geometry_io") + "/x.stl"); }),
                       "can write .ply or .obj"));
  EXPECT_TRUE(contains(error_of([&] { geometry::write_mesh(m, "/nonexistent-dir/x.ply"); }), "cannot open"));
}

// A textured OBJ + MTL + PNG: the welded mesh as without the texture, and beside it the file's 24
// vertices with their texture coordinates (v flipped to glTF's convention) and the PNG's own bytes.
TEST(GeometryIo, KeepsATexturedObjsLook) {
  const std::string dir = work_dir("geometry_io_textured");
  const LoadedMesh r = geometry::load_mesh(write_textured_box(dir));
  EXPECT_EQ(r.mesh.num_vertices(), 8);
  EXPECT_EQ(r.mesh.num_faces(), 12);
  ASSERT_EQ(r.appearance.images.size(), 1u);
  EXPECT_EQ(r.appearance.images[0].bytes, checker_png());
  EXPECT_EQ(r.appearance.images[0].mime, "image/png");
  ASSERT_EQ(r.appearance.parts.size(), 1u);
  const geometry::TexturedPart& p = r.appearance.parts[0];
  EXPECT_EQ(p.image, 0);
  // Corners are split where faces meet with other texture coordinates (assimp joins those that
  // agree in both), so there are more than the welded 8 and at most the file's 24.
  const size_t V = p.positions.size() / 3;
  EXPECT_GT(V, 8u);
  EXPECT_LE(V, 24u);
  ASSERT_EQ(p.uv.size(), V * 2);
  EXPECT_EQ(p.faces.size(), 12u * 3);
  EXPECT_TRUE(r.appearance_notes.empty());
  // Each face maps the whole image: its two triangles together touch the four corners of the UV
  // square, with the OBJ's (u, v) as (u, 1 - v): (0, 0) of the file is (0, 1) here.
  for (size_t t = 0; t < 12; t += 2) {
    std::set<std::pair<float, float>> corners;
    for (size_t k = 0; k < 6; ++k) {
      const int32_t v = p.faces[3 * t + k];
      corners.insert({p.uv[2 * v], p.uv[2 * v + 1]});
    }
    EXPECT_EQ(corners, (std::set<std::pair<float, float>>{{0.f, 0.f}, {0.f, 1.f}, {1.f, 0.f}, {1.f, 1.f}})) << "face " << t / 2;
  }
  const int32_t first = p.faces[0];  // the OBJ's first corner, vt (0, 0)
  EXPECT_EQ(p.uv[2 * first], 0.f);
  EXPECT_EQ(p.uv[2 * first + 1], 1.f);
  // The look's positions are the mesh's points.
  for (size_t v = 0; v < V; ++v) {
    double best = 1e9;
    for (int64_t k = 0; k < r.mesh.num_vertices(); ++k) {
      double d = 0;
      for (int c = 0; c < 3; ++c) d += std::pow(p.positions[3 * v + c] - r.mesh.vertex(k)[c], 2);
      best = std::min(best, d);
    }
    EXPECT_LT(best, 1e-12) << "vertex " << v;
  }
  // A millimetre file's look is scaled with its mesh.
  const std::string mm_dir = work_dir("geometry_io_textured_mm");
  const LoadedMesh mm = geometry::load_mesh(write_textured_box(mm_dir, 1000.0));
  ASSERT_EQ(mm.units, Units::Millimetres);
  ASSERT_EQ(mm.appearance.parts.size(), 1u);
  for (size_t i = 0; i < p.positions.size(); ++i) EXPECT_NEAR(mm.appearance.parts[0].positions[i], p.positions[i], 1e-7);
}

// A texture that is missing or not an image leaves the object plain, with a note that says why.
TEST(GeometryIo, AnUnusableTextureIsANoteNotAnError) {
  const LoadedMesh missing =
      geometry::load_mesh(write_textured_box(work_dir("geometry_io_no_texture"), 1.0, "absent.png", ""));
  EXPECT_TRUE(missing.appearance.empty());
  EXPECT_TRUE(missing.appearance.parts.empty());
  ASSERT_EQ(missing.appearance_notes.size(), 1u);
  EXPECT_TRUE(contains(missing.appearance_notes[0], "'absent.png' not found")) << missing.appearance_notes[0];
  EXPECT_EQ(missing.mesh.num_vertices(), 8);
  const LoadedMesh text =
      geometry::load_mesh(write_textured_box(work_dir("geometry_io_bad_texture"), 1.0, "notes.png", "not an image"));
  EXPECT_TRUE(text.appearance.empty());
  ASSERT_EQ(text.appearance_notes.size(), 1u);
  EXPECT_TRUE(contains(text.appearance_notes[0], "neither PNG nor JPEG")) << text.appearance_notes[0];
  // From memory without its files the OBJ loads plain (its MTL is not there to name a texture).
  const std::string obj = textured_box_obj();
  EXPECT_TRUE(geometry::load_mesh_from_memory(obj.data(), obj.size(), "obj").appearance.empty());
}

// An upload: the OBJ with its MTL and PNG as named bytes. It gets its texture; what the files name
// is found by base name among them and nowhere else (not beside the process, not on the disk).
TEST(GeometryIo, ATexturedObjFromMemoryUsesOnlyTheFilesSentWithIt) {
  const std::string obj = textured_box_obj();
  const std::map<std::string, std::string> files = {
      {"box.mtl", "newmtl checker\nKd 1 1 1\nmap_Kd textures\\checker.png\n"}, {"checker.png", checker_png()}};
  const LoadedMesh r = geometry::load_mesh_from_memory(obj.data(), obj.size(), "obj", {}, files);
  ASSERT_EQ(r.appearance.images.size(), 1u);
  EXPECT_EQ(r.appearance.images[0].bytes, checker_png());
  EXPECT_EQ(r.mesh.num_vertices(), 8);
  // The references of a hostile file: an MTL and a texture outside the set are not read.
  const std::string dir = work_dir("geometry_io_sealed");
  write_textured_box(dir);  // a real box.mtl and checker.png on disk, which must stay unseen
  const std::string outside = textured_box_obj(1.0, dir + "/box.mtl");
  const LoadedMesh sealed = geometry::load_mesh_from_memory(outside.data(), outside.size(), "obj");
  EXPECT_TRUE(sealed.appearance.empty());
  EXPECT_TRUE(sealed.appearance_notes.empty()) << "the MTL on disk was read: " << sealed.appearance_notes[0];
  const std::map<std::string, std::string> only_mtl = {{"box.mtl", "newmtl checker\nmap_Kd " + dir + "/checker.png\n"}};
  const LoadedMesh no_png = geometry::load_mesh_from_memory(obj.data(), obj.size(), "obj", {}, only_mtl);
  EXPECT_TRUE(no_png.appearance.empty());
  ASSERT_EQ(no_png.appearance_notes.size(), 1u);
  EXPECT_TRUE(contains(no_png.appearance_notes[0], "not among the files sent with the mesh")) << no_png.appearance_notes[0];
  // The limit counts the companions too.
  MeshLoadOptions small;
  small.limits.max_file_bytes = int64_t(obj.size()) + 10;
  EXPECT_TRUE(contains(error_of([&] { geometry::load_mesh_from_memory(obj.data(), obj.size(), "obj", small, files); }),
                       "with its files over the limit"));
}

}  // namespace
}  // namespace hoidini::test
