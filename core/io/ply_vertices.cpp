#include "io/ply_vertices.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <sstream>

#include "io/read_file.h"
#include "nn/check.h"

namespace hoidini::io {

namespace {

enum class PlyType { I8, U8, I16, U16, I32, U32, F32, F64 };

PlyType ply_type(const std::string& name, const std::string& path) {
  static const std::pair<const char*, PlyType> kTypes[] = {
      {"char", PlyType::I8},    {"int8", PlyType::I8},     {"uchar", PlyType::U8},
      {"uint8", PlyType::U8},   {"short", PlyType::I16},   {"int16", PlyType::I16},
      {"ushort", PlyType::U16}, {"uint16", PlyType::U16},  {"int", PlyType::I32},
      {"int32", PlyType::I32},  {"uint", PlyType::U32},    {"uint32", PlyType::U32},
      {"float", PlyType::F32},  {"float32", PlyType::F32}, {"double", PlyType::F64},
      {"float64", PlyType::F64}};
  for (const auto& [n, t] : kTypes)
    if (name == n) return t;
  HOI_FAIL(path, ": unknown PLY property type '", name, "'");
}

size_t ply_size(PlyType t) {
  switch (t) {
    case PlyType::I8:
    case PlyType::U8:
      return 1;
    case PlyType::I16:
    case PlyType::U16:
      return 2;
    case PlyType::I32:
    case PlyType::U32:
    case PlyType::F32:
      return 4;
    case PlyType::F64:
      return 8;
  }
  return 0;
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::F32;
  bool list = false;
  PlyType count_type = PlyType::U8;
};
struct PlyElement {
  std::string name;
  int64_t count = 0;
  std::vector<PlyProperty> props;
};

// Reads one binary value of type t at data[pos] with the file's byte order.
class PlyBinary {
 public:
  PlyBinary(const std::string& data, size_t pos, bool big_endian, const std::string& path)
      : d_(data), pos_(pos), big_(big_endian), path_(path) {}
  double read(PlyType t) {
    const size_t n = ply_size(t);
    HOI_CHECK(pos_ + n <= d_.size(), path_, ": the file ends inside its data");
    uint8_t b[8];
    std::memcpy(b, d_.data() + pos_, n);
    pos_ += n;
    if (big_) std::reverse(b, b + n);
    switch (t) {
      case PlyType::I8:
        return static_cast<int8_t>(b[0]);
      case PlyType::U8:
        return b[0];
      case PlyType::I16:
        return get<int16_t>(b);
      case PlyType::U16:
        return get<uint16_t>(b);
      case PlyType::I32:
        return get<int32_t>(b);
      case PlyType::U32:
        return get<uint32_t>(b);
      case PlyType::F32:
        return get<float>(b);
      case PlyType::F64:
        return get<double>(b);
    }
    return 0;
  }

 private:
  template <class T>
  static T get(const uint8_t* b) {
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
  }
  const std::string& d_;
  size_t pos_;
  bool big_;
  const std::string& path_;
};

}  // namespace

std::vector<float> read_ply_vertices(const std::string& path) {
  const std::string data = read_file_or_fail(path, "PLY file");
  const size_t end = data.find("end_header");
  HOI_CHECK(data.rfind("ply", 0) == 0 && end != std::string::npos, path, ": not a PLY file");
  size_t body = data.find('\n', end);
  HOI_CHECK(body != std::string::npos, path, ": not a PLY file");
  ++body;
  std::istringstream header(data.substr(0, end));
  std::string line, format;
  std::vector<PlyElement> elements;
  while (std::getline(header, line)) {
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      ls >> format;
    } else if (word == "element") {
      PlyElement e;
      ls >> e.name >> e.count;
      HOI_CHECK(ls && e.count >= 0, path, ": bad PLY line '", line, "'");
      elements.push_back(e);
    } else if (word == "property") {
      HOI_CHECK(!elements.empty(), path, ": a PLY property before any element");
      PlyProperty p;
      std::string type;
      ls >> type;
      if (type == "list") {
        std::string count_type;
        ls >> count_type >> type;
        p.list = true;
        p.count_type = ply_type(count_type, path);
      }
      p.type = ply_type(type, path);
      ls >> p.name;
      HOI_CHECK(ls, path, ": bad PLY line '", line, "'");
      elements.back().props.push_back(p);
    }
  }
  HOI_CHECK(format == "ascii" || format == "binary_little_endian" || format == "binary_big_endian", path,
            ": unknown PLY format '", format, "'");

  std::vector<float> vertices;
  auto read_elements = [&](auto&& next) {
    for (const PlyElement& e : elements) {
      const bool is_vertex = e.name == "vertex";
      int xyz[3] = {-1, -1, -1};
      for (size_t i = 0; i < e.props.size(); ++i)
        for (int k = 0; k < 3; ++k)
          if (e.props[i].name == std::string(1, static_cast<char>('x' + k)) && !e.props[i].list)
            xyz[k] = static_cast<int>(i);
      if (is_vertex)
        HOI_CHECK(xyz[0] >= 0 && xyz[1] >= 0 && xyz[2] >= 0, path, ": the vertex element lacks x, y or z");
      for (int64_t r = 0; r < e.count; ++r)
        for (size_t i = 0; i < e.props.size(); ++i) {
          const PlyProperty& p = e.props[i];
          const int64_t n = p.list ? static_cast<int64_t>(next(p.count_type)) : 1;
          HOI_CHECK(n >= 0, path, ": a negative PLY list length");
          for (int64_t k = 0; k < n; ++k) {
            const double v = next(p.type);
            if (!is_vertex) continue;
            for (int c = 0; c < 3; ++c)
              if (xyz[c] == static_cast<int>(i)) vertices.push_back(static_cast<float>(v));
          }
        }
      if (is_vertex) return;
    }
    HOI_FAIL(path, ": the PLY file has no vertex element");
  };
  if (format == "ascii") {
    std::istringstream in(data.substr(body));
    read_elements([&](PlyType) {
      double v;
      HOI_CHECK(in >> v, path, ": the file ends inside its data or holds a non-number");
      return v;
    });
  } else {
    PlyBinary in(data, body, format == "binary_big_endian", path);
    read_elements([&](PlyType t) { return in.read(t); });
  }
  for (float x : vertices) HOI_CHECK(std::isfinite(x), path, ": a vertex coordinate is not finite");
  return vertices;
}

}  // namespace hoidini::io
