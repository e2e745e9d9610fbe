#include "data/sequence.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "body/skeleton.h"
#include "nn/atomic_file.h"
#include "nn/safetensors.h"

namespace hoidini::data {

namespace {

constexpr int kJ = body::kJoints, kA = body::kAnchors;

void check_field(const std::vector<float>& v, int64_t n, const std::string& id, const char* field) {
  HOI_CHECK(static_cast<int64_t>(v.size()) == n, "sequence '", id, "': ", field, " has ", v.size(),
            " values, expected ", n);
  for (float x : v) HOI_CHECK(std::isfinite(x), "sequence '", id, "': ", field, " has a non-finite value");
}

struct Field {
  const char* name;
  std::vector<float> Sequence::*member;
  int64_t per_frame;
  std::initializer_list<int64_t> shape;  // per frame
};
const Field kFields[] = {{"pose", &Sequence::pose, kJ * 3, {kJ, 3}},
                         {"trans", &Sequence::trans, 3, {3}},
                         {"joints", &Sequence::joints, kJ * 3, {kJ, 3}},
                         {"object_rot", &Sequence::object_rot, 9, {3, 3}},
                         {"object_trans", &Sequence::object_trans, 3, {3}},
                         {"contacts", &Sequence::contacts, kA, {kA}},
                         {"local_points", &Sequence::local_points, kA * 3, {kA, 3}}};

nn::Shape frame_shape(int64_t frames, std::initializer_list<int64_t> per_frame) {
  nn::Shape s;
  s.dims[s.rank++] = frames;
  for (int64_t d : per_frame) s.dims[s.rank++] = d;
  return s;
}

}  // namespace

void Sequence::validate() const {
  const int64_t F = frames();
  HOI_CHECK(F >= 3, "sequence '", id, "': ", F, " frames (at least 3 are needed)");
  HOI_CHECK(fps > 0, "sequence '", id, "': fps must be positive");
  for (const Field& f : kFields) check_field(this->*f.member, F * f.per_frame, id, f.name);
  for (float x : table) HOI_CHECK(std::isfinite(x), "sequence '", id, "': table has a non-finite value");
}

repr::Motion<const float> Sequence::motion(int64_t first, int64_t count) const {
  HOI_CHECK(first >= 0 && count > 0 && first + count <= frames(), "sequence '", id, "': frames [", first,
            ", ", first + count, ") outside [0, ", frames(), ")");
  auto view = [&](const std::vector<float>& v, int64_t per_frame, std::initializer_list<int64_t> shape) {
    return nn::CView<float>(v.data() + first * per_frame, frame_shape(count, shape));
  };
  return {view(pose, kJ * 3, {kJ, 3}),        view(trans, 3, {3}),        view(joints, kJ * 3, {kJ, 3}),
          view(object_rot, 9, {3, 3}),        view(object_trans, 3, {3}), view(contacts, kA, {kA}),
          view(local_points, kA * 3, {kA, 3})};
}

void write_sequence(const std::string& path, const Sequence& s) {
  s.validate();
  nn::SafeTensorsWriter w;
  for (const Field& f : kFields)
    w.add<float>(f.name, nn::CView<float>((s.*f.member).data(), frame_shape(s.frames(), f.shape)));
  w.add<float>("table", nn::CView<float>(s.table.data(), nn::Shape{4, 3}));
  w.set_metadata("id", s.id);
  w.set_metadata("prompt", s.prompt);
  w.set_metadata("object", s.object);
  w.set_metadata("action", s.action);
  w.set_metadata("hand", s.hand);
  w.set_metadata("body", s.body);
  w.set_metadata("fps", std::to_string(s.fps));
  w.write(path);
}

Sequence read_sequence(const std::string& path) {
  const nn::SafeTensorsFile f = nn::SafeTensorsFile::read(path);
  Sequence s;
  auto meta = [&](const char* key) {
    const auto it = f.metadata().find(key);
    HOI_CHECK(it != f.metadata().end(), path, ": metadata '", key, "' is missing");
    return it->second;
  };
  s.id = meta("id");
  s.prompt = meta("prompt");
  s.object = meta("object");
  s.action = meta("action");
  s.hand = meta("hand");
  s.body = meta("body");
  s.fps = std::stod(meta("fps"));
  for (const Field& fd : kFields) s.*fd.member = f.values<float>(fd.name);
  const auto table = f.values<float>("table");
  HOI_CHECK(table.size() == 12, path, ": table must hold 4 corners");
  std::copy(table.begin(), table.end(), s.table.begin());
  s.validate();
  return s;
}

Dataset Dataset::create(const std::string& dir) {
  std::filesystem::create_directories(dir);
  Dataset d;
  d.dir_ = dir;
  return d;
}

Dataset Dataset::open(const std::string& dir) {
  const std::string index = dir + "/index.json";
  std::ifstream in(index);
  HOI_CHECK(in, index, ": cannot read the dataset index");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    HOI_FAIL(index, ": not valid JSON (", e.what(), ")");
  }
  HOI_CHECK(j.is_object() && j.contains("sequences") && j["sequences"].is_array(), index,
            ": expected an object with a 'sequences' array");
  Dataset d;
  d.dir_ = dir;
  for (const auto& e : j["sequences"]) {
    DatasetEntry x;
    try {
      x.id = e.at("id");
      x.file = e.at("file");
      x.prompt = e.at("prompt");
      x.object = e.at("object");
      x.action = e.at("action");
      x.hand = e.at("hand");
      x.split = e.at("split");
      x.frames = e.at("frames");
    } catch (const nlohmann::json::exception& err) {
      HOI_FAIL(index, ": entry ", d.entries_.size(), ": ", err.what());
    }
    HOI_CHECK(std::filesystem::exists(dir + "/" + x.file), index, ": sequence file '", x.file,
              "' is missing");
    d.entries_.push_back(std::move(x));
  }
  return d;
}

std::vector<DatasetEntry> Dataset::split(const std::string& name) const {
  std::vector<DatasetEntry> out;
  for (const auto& e : entries_)
    if (e.split == name) out.push_back(e);
  return out;
}

Sequence Dataset::load(const DatasetEntry& e) const {
  return read_sequence(dir_ + "/" + e.file);
}

void Dataset::add(const Sequence& s, const std::string& split) {
  HOI_CHECK(split == "train" || split == "val" || split == "test", "dataset: unknown split '", split, "'");
  for (const auto& e : entries_) HOI_CHECK(e.id != s.id, "dataset: sequence id '", s.id, "' added twice");
  const std::string file = s.id + ".safetensors";
  write_sequence(dir_ + "/" + file, s);
  entries_.push_back({s.id, file, s.prompt, s.object, s.action, s.hand, split, s.frames()});
}

void Dataset::write_index() const {
  nlohmann::json seqs = nlohmann::json::array();
  for (const auto& e : entries_)
    seqs.push_back({{"id", e.id},
                    {"file", e.file},
                    {"prompt", e.prompt},
                    {"object", e.object},
                    {"action", e.action},
                    {"hand", e.hand},
                    {"split", e.split},
                    {"frames", e.frames}});
  const std::string text =
      nlohmann::json{{"format", "hoidini-dataset"}, {"version", 1}, {"sequences", seqs}}.dump(1);
  nn::write_file_atomically(dir_ + "/index.json", [&](std::ostream& out) { out << text << '\n'; });
}

}  // namespace hoidini::data
