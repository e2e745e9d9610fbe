#include "body/body_io.h"

#include "nn/check.h"
#include "nn/safetensors.h"

namespace hoidini::body {
namespace {

constexpr const char* kFormat = "hoidini-body";
constexpr const char* kVersion = "1";
constexpr Part kParts[] = {Part::LeftHand, Part::RightHand, Part::LeftForeArm, Part::RightForeArm,
                           Part::LeftArm,  Part::RightArm,  Part::Hips,        Part::Spine,
                           Part::Spine1,   Part::Spine2};
constexpr const char* kSides[] = {"left", "right"};

template <class T>
void add(nn::SafeTensorsWriter& w, const std::string& name, const std::vector<T>& v, int64_t cols = 0) {
  const int64_t n = static_cast<int64_t>(v.size());
  const nn::Shape s = cols > 0 ? nn::Shape{n / cols, cols} : nn::Shape{n};
  w.add<T>(name, nn::CView<T>{v.data(), s});
}

// The tensor's values after checking its rank and, for matrices, its column count.
template <class T>
std::vector<T> get(const nn::SafeTensorsFile& f, const std::string& name, int64_t cols = 0) {
  const nn::TensorRecord& r = f.get(name);
  if (cols > 0)
    HOI_CHECK(r.shape.size() == 2 && r.shape[1] == cols, f.origin(), ": tensor '", name, "' must be [n, ",
              cols, "]");
  else
    HOI_CHECK(r.shape.size() == 1, f.origin(), ": tensor '", name, "' must be one-dimensional");
  return f.values<T>(name);
}

}  // namespace

void save_body_model(const BodyModel& m, const std::string& path,
                     const std::map<std::string, std::string>& extra_metadata) {
  m.validate();
  nn::SafeTensorsWriter w;
  for (const auto& [k, v] : extra_metadata) w.set_metadata(k, v);
  w.set_metadata("format", kFormat);
  w.set_metadata("version", kVersion);
  w.set_metadata("name", m.name);
  add(w, "rest_vertices", m.rest_vertices, 3);
  add(w, "faces", m.faces, 3);
  add(w, "rest_joints", std::vector<float>(m.rest_joints.begin(), m.rest_joints.end()), 3);
  add(w, "skin_offsets", m.skin_offsets);
  add(w, "skin_joints", m.skin_joints);
  add(w, "skin_weights", m.skin_weights);
  if (m.has_pose_dirs()) add(w, "pose_dirs", m.pose_dirs, (kJoints - 1) * 9);
  add(w, "anchors", std::vector<int32_t>(m.anchors.begin(), m.anchors.end()));
  for (int s = 0; s < 2; ++s) {
    const std::string p = std::string("hand_") + kSides[s] + "_";
    add(w, p + "vertices", m.hands[s].vertices);
    add(w, p + "rim", m.hands[s].rim);
    add(w, p + "faces", m.hands[s].faces, 3);
  }
  for (Part part : kParts) add(w, std::string("part_") + part_name(part), m.parts.at(part));
  w.write(path);
}

std::map<std::string, std::string> body_model_metadata(const std::string& path) {
  return nn::SafeTensorsFile::read(path).metadata();
}

BodyModel load_body_model(const std::string& path) {
  const nn::SafeTensorsFile f = nn::SafeTensorsFile::read(path);
  const auto& meta = f.metadata();
  const auto format = meta.find("format"), version = meta.find("version"), name = meta.find("name");
  HOI_CHECK(format != meta.end() && format->second == kFormat, path, ": not a body model file (format '",
            format == meta.end() ? "" : format->second, "')");
  HOI_CHECK(version != meta.end() && version->second == kVersion, path, ": body model version '",
            version == meta.end() ? "" : version->second, "', this build reads version ", kVersion);
  BodyModel m;
  m.name = name == meta.end() ? path : name->second;
  m.rest_vertices = get<float>(f, "rest_vertices", 3);
  m.faces = get<int32_t>(f, "faces", 3);
  const std::vector<float> joints = get<float>(f, "rest_joints", 3);
  HOI_CHECK(joints.size() == m.rest_joints.size(), path, ": rest_joints must be [", kJoints, ", 3]");
  std::copy(joints.begin(), joints.end(), m.rest_joints.begin());
  m.skin_offsets = get<int32_t>(f, "skin_offsets");
  m.skin_joints = get<int32_t>(f, "skin_joints");
  m.skin_weights = get<float>(f, "skin_weights");
  if (f.find("pose_dirs")) m.pose_dirs = get<float>(f, "pose_dirs", (kJoints - 1) * 9);
  const std::vector<int32_t> anchors = get<int32_t>(f, "anchors");
  HOI_CHECK(anchors.size() == m.anchors.size(), path, ": anchors must be [", kAnchors, "]");
  std::copy(anchors.begin(), anchors.end(), m.anchors.begin());
  for (int s = 0; s < 2; ++s) {
    const std::string p = std::string("hand_") + kSides[s] + "_";
    m.hands[s].vertices = get<int32_t>(f, p + "vertices");
    m.hands[s].rim = get<int32_t>(f, p + "rim");
    m.hands[s].faces = get<int32_t>(f, p + "faces", 3);
  }
  for (Part part : kParts) m.parts[part] = get<int32_t>(f, std::string("part_") + part_name(part));
  m.validate();
  return m;
}

}  // namespace hoidini::body
