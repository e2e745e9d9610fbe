#include "geometry/clean.h"

#include <bit>
#include <cstring>
#include <unordered_map>
#include <vector>

namespace hoidini::geometry {

namespace {
struct Key {
  uint32_t x, y, z;
  bool operator==(const Key&) const = default;
};
struct KeyHash {
  size_t operator()(const Key& k) const {
    uint64_t h = k.x * 0x9E3779B97F4A7C15ull;
    h ^= (h >> 29) ^ (k.y * 0xBF58476D1CE4E5B9ull);
    h ^= (h >> 31) ^ (k.z * 0x94D049BB133111EBull);
    return static_cast<size_t>(h ^ (h >> 32));
  }
};
uint32_t bits(float x) {
  return std::bit_cast<uint32_t>(x == 0.0f ? 0.0f : x);
}
}  // namespace

CleanReport clean(Mesh& m) {
  CleanReport r;
  // 1. Merge identical positions: remap[v] = representative (the first vertex at that position).
  std::vector<int32_t> remap(m.num_vertices());
  std::unordered_map<Key, int32_t, KeyHash> first;
  first.reserve(m.num_vertices());
  for (int64_t v = 0; v < m.num_vertices(); ++v) {
    const float* p = m.vertex(v);
    const auto [it, inserted] =
        first.emplace(Key{bits(p[0]), bits(p[1]), bits(p[2])}, static_cast<int32_t>(v));
    remap[v] = it->second;
    if (!inserted) ++r.merged_vertices;
  }
  // 2. Drop faces that collapsed.
  std::vector<int32_t> faces;
  faces.reserve(m.faces.size());
  for (int64_t f = 0; f < m.num_faces(); ++f) {
    const int32_t a = remap[m.face(f)[0]], b = remap[m.face(f)[1]], c = remap[m.face(f)[2]];
    if (a == b || b == c || a == c) {
      ++r.dropped_faces;
      continue;
    }
    faces.insert(faces.end(), {a, b, c});
  }
  // 3. Renumber the used vertices in first-use order.
  std::vector<int32_t> id(m.num_vertices(), -1);
  std::vector<float> vertices;
  vertices.reserve(m.vertices.size());
  for (int32_t& v : faces) {
    if (id[v] < 0) {
      id[v] = static_cast<int32_t>(vertices.size() / 3);
      vertices.insert(vertices.end(), m.vertex(v), m.vertex(v) + 3);
    }
    v = id[v];
  }
  r.dropped_vertices = m.num_vertices() - r.merged_vertices - static_cast<int64_t>(vertices.size() / 3);
  m.vertices = std::move(vertices);
  m.faces = std::move(faces);
  return r;
}

}  // namespace hoidini::geometry
