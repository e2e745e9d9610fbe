#include "geometry/mesh_io.h"

#include "geometry/appearance_reader.h"
#include "geometry/frames.h"
#include "geometry/sealed_files.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <utility>

#include "io/read_file.h"
#include "nn/check.h"

namespace hoidini::geometry {

namespace {

std::string lower_extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  if (!e.empty() && e[0] == '.') e.erase(0, 1);
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

void check_format(const std::string& format, const std::string& what) {
  const auto& f = mesh_formats();
  if (std::find(f.begin(), f.end(), format) != f.end()) return;
  std::string list;
  for (const auto& s : f) list += (list.empty() ? "" : ", ") + s;
  HOI_FAIL(what, ": unknown mesh format '", format, "' (supported: ", list, ")");
}

// assimp's messages can span lines; ours are one line.
std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::replace(s.begin(), s.end(), '\r', ' ');
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s.empty() ? "unknown error" : s;
}

constexpr unsigned kImportFlags =
    aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_ValidateDataStructure;

Mesh merge(const aiScene& s, const std::string& what, const MeshLimits& limits, int64_t* count) {
  const auto inst = scene_instances(s);
  int64_t nv = 0, nf = 0;
  for (const auto& [m, t] : inst) {
    nv += m->mNumVertices;
    nf += m->mNumFaces;
  }
  HOI_CHECK(nv <= limits.max_vertices, what, ": ", nv, " vertices, over the limit of ", limits.max_vertices);
  HOI_CHECK(nf <= limits.max_faces, what, ": ", nf, " faces, over the limit of ", limits.max_faces);
  Mesh out;
  out.vertices.reserve(3 * nv);
  out.faces.reserve(3 * nf);
  for (const auto& [m, t] : inst) {
    const int32_t base = static_cast<int32_t>(out.num_vertices());
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const aiVector3D p = t * m->mVertices[v];
      for (float x : {p.x, p.y, p.z}) {
        HOI_CHECK(std::isfinite(x), what, ": non-finite vertex coordinate (", x, ")");
        out.vertices.push_back(x);
      }
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& face = m->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      for (unsigned k = 0; k < 3; ++k) {
        HOI_CHECK(face.mIndices[k] < m->mNumVertices, what, ": face index out of range");
        out.faces.push_back(base + static_cast<int32_t>(face.mIndices[k]));
      }
    }
  }
  *count = static_cast<int64_t>(inst.size());
  return out;
}

// Chooses the units (see MeshLoadOptions) and scales the mesh to metres.
void apply_units(LoadedMesh& r, Units units, const std::string& what) {
  const double d = bounds(r.mesh).diagonal();
  const auto plausible = [](double x) { return x >= 0.01 && x <= 3.0; };
  const auto fits = [](double x) { return x >= 0.02 && x <= 1.0; };
  char size[64];
  std::snprintf(size, sizeof size, "%.6g", d);
  if (units == Units::Auto) {
    if (plausible(d)) {
      units = Units::Metres;
    } else {
      HOI_CHECK(d > 3.0, what, ": bounding-box diagonal ", size,
                " m is too small for a hand-held object (under 1 cm)");
      if (fits(d * 0.001))
        units = Units::Millimetres;
      else if (fits(d * 0.01))
        units = Units::Centimetres;
      else
        HOI_FAIL(what, ": bounding-box diagonal ", size,
                 " is implausible for a hand-held object in metres, centimetres or millimetres");
      r.units_note = detail::concat("bounding-box diagonal ", size,
                                    " is implausible in metres (over 3 m); read as ", units_name(units));
    }
  }
  r.units = units;
  r.scale = units == Units::Millimetres ? 0.001 : units == Units::Centimetres ? 0.01 : 1.0;
  if (r.scale != 1.0) scale(r.mesh, r.scale);
  const double dm = d * r.scale;
  std::snprintf(size, sizeof size, "%.6g", dm);
  HOI_CHECK(plausible(dm), what, ": bounding-box diagonal ", size, " m (as ", units_name(units),
            ") is implausible for a hand-held object (outside 1 cm .. 3 m)");
}

// `textures`: where the file's texture files are.
LoadedMesh finish(const aiScene* s, const Assimp::Importer& imp, const std::string& format,
                  const std::string& what, const MeshLoadOptions& o, const TextureFiles& textures) {
  HOI_CHECK(s != nullptr, what, ": cannot read (", one_line(imp.GetErrorString()), ")");
  LoadedMesh r;
  r.format = format;
  r.mesh = merge(*s, what, o.limits, &r.source_meshes);
  r.appearance = read_appearance(*s, textures, {}, r.appearance_notes);
  r.clean = clean(r.mesh);
  HOI_CHECK(r.mesh.num_faces() > 0, what, ": no triangles (", r.source_meshes, " meshes, ",
            r.clean.dropped_faces, " degenerate faces)");
  HOI_CHECK(surface_area(r.mesh) > 0, what, ": no surface (all ", r.mesh.num_faces(),
            " faces have zero area)");
  if (o.gltf_to_z_up && (format == "gltf" || format == "glb")) {
    for (int64_t v = 0; v < r.mesh.num_vertices(); ++v) {
      float* p = r.mesh.vertices.data() + 3 * v;
      const float q[3] = {p[0], p[1], p[2]};
      for (int i = 0; i < 3; ++i)
        p[i] = kGltfFrame[3 * i] * q[0] + kGltfFrame[3 * i + 1] * q[1] + kGltfFrame[3 * i + 2] * q[2];
    }
    r.converted_y_up = true;
  }
  apply_units(r, o.units, what);
  static const float kIdentity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  r.appearance.transform(r.converted_y_up ? kGltfFrame : kIdentity, r.scale);
  return r;
}

}  // namespace

const char* units_name(Units u) {
  switch (u) {
    case Units::Auto:
      return "auto";
    case Units::Metres:
      return "metres";
    case Units::Centimetres:
      return "centimetres";
    case Units::Millimetres:
      return "millimetres";
  }
  return "?";
}

const std::vector<std::string>& mesh_formats() {
  static const std::vector<std::string> f{"obj", "ply", "stl", "off", "gltf", "glb"};
  return f;
}

LoadedMesh load_mesh(const std::string& path, const MeshLoadOptions& options) {
  const std::string what = "mesh file '" + path + "'";
  const std::string format = lower_extension(path);
  check_format(format, what);
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  HOI_CHECK(!ec, what, ": cannot read (", ec.message(), ")");
  HOI_CHECK(static_cast<int64_t>(bytes) <= options.limits.max_file_bytes, what, ": ", bytes,
            " bytes, over the limit of ", options.limits.max_file_bytes);
  Assimp::Importer imp;
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  const TextureFiles beside = [dir](const std::string& name, int64_t max_bytes, std::string& why) -> std::optional<std::string> {
    std::string relative = name;
    std::replace(relative.begin(), relative.end(), '\\', '/');  // MTL files written on Windows
    const std::filesystem::path file = dir / relative;
    std::error_code ec;
    const auto size = std::filesystem::file_size(file, ec);
    if (ec) return std::nullopt;
    if (static_cast<int64_t>(size) > max_bytes) return why = "is over the size limit", std::nullopt;
    return io::read_file(file.string());
  };
  return finish(imp.ReadFile(path, kImportFlags), imp, format, what, options, beside);
}

LoadedMesh load_mesh_from_memory(const void* data, size_t bytes, const std::string& format,
                                 const MeshLoadOptions& options, const std::map<std::string, std::string>& companions) {
  const std::string what = "mesh data (" + format + ", " + std::to_string(bytes) + " bytes)";
  check_format(format, what);
  HOI_CHECK(bytes > 0, what, ": empty");
  HOI_CHECK(static_cast<int64_t>(bytes) <= options.limits.max_file_bytes, what, ": over the limit of ",
            options.limits.max_file_bytes, " bytes");
  // Read through a sealed set: the mesh and the files given with it are the only files there are.
  SealedFiles files;
  const std::string main = "upload." + format;
  files.add(main, std::string_view(static_cast<const char*>(data), bytes));
  int64_t total = static_cast<int64_t>(bytes);
  for (const auto& [name, content] : companions) {
    HOI_CHECK(SealedFiles::base_name(name) != main, what, ": a companion file may not be called '", main, "'");
    files.add(name, content);
    total += static_cast<int64_t>(content.size());
  }
  HOI_CHECK(total <= options.limits.max_file_bytes, what, ": with its files over the limit of ",
            options.limits.max_file_bytes, " bytes");
  const TextureFiles given = [&files](const std::string& name, int64_t max_bytes, std::string& why) -> std::optional<std::string> {
    const auto b = files.find(name);
    if (!b) return why = "is not among the files sent with the mesh", std::nullopt;
    if (static_cast<int64_t>(b->size()) > max_bytes) return why = "is over the size limit", std::nullopt;
    return std::string(*b);
  };
  Assimp::Importer imp;
  imp.SetIOHandler(files.io());
  return finish(imp.ReadFile(main, kImportFlags), imp, format, what, options, given);
}

namespace {

void write_ply(const Mesh& m, std::FILE* f) {
  static_assert(std::endian::native == std::endian::little, "the PLY writer assumes a little-endian host");
  std::fprintf(f,
               "ply\nformat binary_little_endian 1.0\ncomment hoidini mesh, metres, Z up\n"
               "element vertex %lld\nproperty float x\nproperty float y\nproperty float z\n"
               "element face %lld\nproperty list uchar int vertex_indices\nend_header\n",
               static_cast<long long>(m.num_vertices()), static_cast<long long>(m.num_faces()));
  std::fwrite(m.vertices.data(), sizeof(float), m.vertices.size(), f);
  std::vector<unsigned char> rec(1 + 3 * sizeof(int32_t));
  rec[0] = 3;
  for (int64_t i = 0; i < m.num_faces(); ++i) {
    std::memcpy(rec.data() + 1, m.face(i), 3 * sizeof(int32_t));
    std::fwrite(rec.data(), 1, rec.size(), f);
  }
}

void write_obj(const Mesh& m, std::FILE* f) {
  std::fputs("# hoidini mesh, metres, Z up\n", f);
  char buf[128];
  for (int64_t v = 0; v < m.num_vertices(); ++v) {
    char* p = buf;
    *p++ = 'v';
    for (int k = 0; k < 3; ++k) {
      *p++ = ' ';
      p = std::to_chars(p, buf + sizeof buf, m.vertex(v)[k]).ptr;  // shortest round-trip, no locale
    }
    *p++ = '\n';
    std::fwrite(buf, 1, p - buf, f);
  }
  for (int64_t i = 0; i < m.num_faces(); ++i)
    std::fprintf(f, "f %d %d %d\n", m.face(i)[0] + 1, m.face(i)[1] + 1, m.face(i)[2] + 1);
}

}  // namespace

void write_mesh(const Mesh& m, const std::string& path) {
  m.validate();
  const std::string format = lower_extension(path);
  HOI_CHECK(format == "ply" || format == "obj", "write_mesh '", path, "': can write .ply or .obj, not '",
            format, "'");
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "wb"), &std::fclose);
  HOI_CHECK(f != nullptr, "write_mesh '", path, "': cannot open for writing (", std::strerror(errno), ")");
  if (format == "ply")
    write_ply(m, f.get());
  else
    write_obj(m, f.get());
  const bool ok = !std::ferror(f.get());
  HOI_CHECK(std::fclose(f.release()) == 0 && ok, "write_mesh '", path, "': write failed");
}

}  // namespace hoidini::geometry
