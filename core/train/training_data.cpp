#include "train/training_data.h"

#include <cstdio>
#include <fstream>
#include <iterator>

#include "geometry/mesh_io.h"
#include "geometry/sampling.h"
#include "repr/features.h"

namespace hoidini::train {

namespace {

// FNV-1a, 64 bit: enough to tell datasets apart (it is a fingerprint, not a signature).
class Fnv1a {
 public:
  void add(const void* data, size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) h_ = (h_ ^ p[i]) * 0x100000001b3ull;
  }
  // The name and length go in first, so moving bytes between files changes the hash.
  void add_file(const std::string& name, const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    HOI_CHECK(in, path, ": cannot read");
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const uint64_t n = bytes.size();
    add(name.data(), name.size() + 1);
    add(&n, sizeof n);
    add(bytes.data(), bytes.size());
  }
  std::string hex() const {
    char s[17];
    std::snprintf(s, sizeof s, "%016llx", static_cast<unsigned long long>(h_));
    return s;
  }

 private:
  uint64_t h_ = 0xcbf29ce484222325ull;
};

}  // namespace

TrainingData TrainingData::load(const std::string& dir, const ObjectResolver& resolve) {
  const data::Dataset ds = data::Dataset::open(dir);
  TrainingData d;
  d.dir_ = dir;
  Fnv1a hash;
  hash.add_file("index.json", dir + "/index.json");
  for (const auto& e : ds.entries()) {
    if (e.split != "train" && e.split != "val") continue;
    hash.add_file(e.file, dir + "/" + e.file);
    data::Sequence s = ds.load(e);
    if (!d.meshes_.count(s.object)) {
      const std::string path = resolve(s.object);
      geometry::Mesh m = geometry::load_mesh(path).mesh;
      geometry::centre_at_vertex_mean(m);
      hash.add_file("object " + s.object, path);
      d.meshes_.emplace(s.object, std::move(m));
    }
    (e.split == "train" ? d.train_ : d.val_).push_back(std::move(s));
  }
  HOI_CHECK(!d.train_.empty(), dir, ": the dataset has no sequence in its train split");
  d.fingerprint_ = hash.hex();
  return d;
}

Window make_window(const TrainingData& data, const data::Sequence& s, int64_t start, const WindowOptions& o,
                   nn::Rng& rng, bool with_cloud) {
  const int64_t F = o.frames, D = repr::kFeatureDim;
  const data::PlaneTransform tf =
      o.augment ? data::draw_plane_transform(rng, o.plane) : data::PlaneTransform{};
  const data::WindowMotion motion = data::cut_window(s, start, F, tf);
  Window w;
  w.features.resize(F * D);
  std::vector<float> tfms(F * 16);
  const nn::View<float> feats(w.features.data(), {F, D});
  repr::encode<float>(feats, nn::View<float>(tfms.data(), {F, 4, 4}), motion.view());
  repr::root_transform<float>(nn::View<float>(w.root_tfm.data(), {4, 4}), feats,
                              nn::CView<float>(tfms.data(), {4, 4}), 0);
  if (with_cloud) {
    geometry::SurfaceSamples c = geometry::sample_surface(data.object(s), o.n_points, rng);
    w.points = std::move(c.points);
    w.normals = std::move(c.normals);
    if (o.augment) data::augment_cloud(w.points, w.normals, rng, o.cloud);
  }
  return w;
}

}  // namespace hoidini::train
