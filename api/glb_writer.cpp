#include "glb_writer.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <numeric>
#include <sstream>

#include "body/rotations.h"
#include "nn/atomic_file.h"
#include "nn/check.h"

namespace hoidini::api {

namespace {

// Accumulates the single binary buffer: every bufferView starts 4-byte aligned (glTF's accessor
// alignment rule), one bufferView per accessor.
class GlbBuilder {
 public:
  tinygltf::Model model;

  GlbBuilder() {
    model.asset.version = "2.0";
    model.asset.generator = "hoidini";
    model.buffers.emplace_back();
  }

  // An accessor over `bytes`; target 0 = none (animation and inverse-bind data must not have one).
  int accessor(const void* bytes, size_t size, int component, int type, size_t count, int target,
               std::vector<double> min = {}, std::vector<double> max = {}) {
    auto& data = model.buffers[0].data;
    data.resize((data.size() + 3) / 4 * 4, 0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = data.size();
    view.byteLength = size;
    view.target = target;
    const auto* p = static_cast<const uint8_t*>(bytes);
    data.insert(data.end(), p, p + size);
    model.bufferViews.push_back(view);
    tinygltf::Accessor acc;
    acc.bufferView = static_cast<int>(model.bufferViews.size()) - 1;
    acc.componentType = component;
    acc.type = type;
    acc.count = count;
    acc.minValues = std::move(min);
    acc.maxValues = std::move(max);
    model.accessors.push_back(acc);
    return static_cast<int>(model.accessors.size()) - 1;
  }

  // Float attribute of `width` components per element; min/max from the float values themselves
  // (the validator compares them in float32).
  int floats(const std::vector<float>& v, int width, int type, int target, bool bounds) {
    std::vector<double> lo, hi;
    if (bounds) {
      lo.assign(width, INFINITY);
      hi.assign(width, -INFINITY);
      for (size_t i = 0; i < v.size(); ++i) {
        lo[i % width] = std::min<double>(lo[i % width], v[i]);
        hi[i % width] = std::max<double>(hi[i % width], v[i]);
      }
    }
    return accessor(v.data(), v.size() * sizeof(float), TINYGLTF_COMPONENT_TYPE_FLOAT, type, v.size() / width,
                    target, std::move(lo), std::move(hi));
  }

  int material(const char* name, std::vector<double> color, double roughness) {
    tinygltf::Material m;
    m.name = name;
    m.pbrMetallicRoughness.baseColorFactor = std::move(color);
    m.pbrMetallicRoughness.metallicFactor = 0.0;
    m.pbrMetallicRoughness.roughnessFactor = roughness;
    model.materials.push_back(m);
    return static_cast<int>(model.materials.size()) - 1;
  }

  int mesh(const char* name, const std::vector<float>& positions, const std::vector<int32_t>& faces,
           int material, const SkinAttributes* skin) {
    tinygltf::Mesh mesh;
    mesh.name = name;
    mesh.primitives.push_back(primitive(positions, faces, material, skin, nullptr));
    model.meshes.push_back(mesh);
    return static_cast<int>(model.meshes.size()) - 1;
  }

  // A mesh of the appearance's parts, textured ones with their image's material, plain ones with
  // the material `plain_material()` makes (called once, if there is a plain part).
  int mesh(const char* name, const geometry::Appearance& look, const std::function<int()>& plain_material) {
    std::vector<int> textured;
    for (const geometry::TextureImage& im : look.images) textured.push_back(texture_material(im));
    int plain = -1;
    tinygltf::Mesh mesh;
    mesh.name = name;
    for (const geometry::TexturedPart& p : look.parts) {
      if (p.image < 0 && plain < 0) plain = plain_material();
      mesh.primitives.push_back(primitive(p.positions, p.faces, p.image >= 0 ? textured[p.image] : plain, nullptr,
                                          p.image >= 0 ? &p.uv : nullptr));
    }
    model.meshes.push_back(mesh);
    return static_cast<int>(model.meshes.size()) - 1;
  }

  // A white, rough material whose base colour is `im`, embedded in the buffer as it is.
  int texture_material(const geometry::TextureImage& im) {
    auto& data = model.buffers[0].data;
    data.resize((data.size() + 3) / 4 * 4, 0);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = data.size();
    view.byteLength = im.bytes.size();
    data.insert(data.end(), im.bytes.begin(), im.bytes.end());
    model.bufferViews.push_back(view);
    tinygltf::Image image;
    image.bufferView = static_cast<int>(model.bufferViews.size()) - 1;
    image.mimeType = im.mime;
    model.images.push_back(image);
    if (model.samplers.empty()) {  // one sampler for every texture: linear, mipmapped, repeating
      tinygltf::Sampler s;
      s.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
      s.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
      model.samplers.push_back(s);
    }
    tinygltf::Texture t;
    t.sampler = 0;
    t.source = static_cast<int>(model.images.size()) - 1;
    model.textures.push_back(t);
    const int m = material("object_texture", {1.0, 1.0, 1.0, 1.0}, 0.6);
    model.materials[m].pbrMetallicRoughness.baseColorTexture.index = static_cast<int>(model.textures.size()) - 1;
    return m;
  }

  tinygltf::Primitive primitive(const std::vector<float>& positions, const std::vector<int32_t>& faces, int material,
                                const SkinAttributes* skin, const std::vector<float>* uv) {
    geometry::Mesh m{positions, faces};
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;  // tinygltf's default (-1) is invalid glTF
    prim.material = material;
    prim.attributes["POSITION"] =
        floats(positions, 3, TINYGLTF_TYPE_VEC3, TINYGLTF_TARGET_ARRAY_BUFFER, true);
    prim.attributes["NORMAL"] =
        floats(geometry::vertex_normals(m), 3, TINYGLTF_TYPE_VEC3, TINYGLTF_TARGET_ARRAY_BUFFER, false);
    if (skin) {
      prim.attributes["JOINTS_0"] =
          accessor(skin->joints.data(), skin->joints.size(), TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE,
                   TINYGLTF_TYPE_VEC4, skin->joints.size() / 4, TINYGLTF_TARGET_ARRAY_BUFFER);
      prim.attributes["WEIGHTS_0"] =
          floats(skin->weights, 4, TINYGLTF_TYPE_VEC4, TINYGLTF_TARGET_ARRAY_BUFFER, false);
    }
    if (uv) prim.attributes["TEXCOORD_0"] = floats(*uv, 2, TINYGLTF_TYPE_VEC2, TINYGLTF_TARGET_ARRAY_BUFFER, false);
    if (m.num_vertices() < 65536) {
      const std::vector<uint16_t> idx(faces.begin(), faces.end());
      prim.indices = accessor(idx.data(), idx.size() * 2, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
                              TINYGLTF_TYPE_SCALAR, idx.size(), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    } else {
      const std::vector<uint32_t> idx(faces.begin(), faces.end());
      prim.indices = accessor(idx.data(), idx.size() * 4, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
                              TINYGLTF_TYPE_SCALAR, idx.size(), TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    }
    return prim;
  }

  void channel(tinygltf::Animation& a, int input, int output, int node, const char* path) {
    tinygltf::AnimationSampler s;
    s.input = input;
    s.output = output;
    s.interpolation = "LINEAR";
    a.samplers.push_back(s);
    tinygltf::AnimationChannel c;
    c.sampler = static_cast<int>(a.samplers.size()) - 1;
    c.target_node = node;
    c.target_path = path;
    a.channels.push_back(c);
  }
};

void mat3_mul(float* out, const float* a, const float* b) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      out[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
}

// Rotation matrices [n, 9] -> glTF quaternions [n, 4] (x, y, z, w), unit in float, each key in the
// hemisphere of the previous one of its track (tracks are `stride` apart) so viewers' slerp takes
// the short way.
std::vector<float> gltf_quaternions(const std::vector<float>& rotations, int64_t n, int64_t stride) {
  std::vector<float> wxyz(n * 4), out(n * 4);
  body::matrix_to_quaternion<float>(nn::View<float>(wxyz.data(), {n, 4}),
                                    nn::CView<float>(rotations.data(), {n, 3, 3}));
  for (int64_t k = 0; k < n; ++k) {
    float* q = out.data() + 4 * k;
    const float* s = wxyz.data() + 4 * k;
    q[0] = s[1], q[1] = s[2], q[2] = s[3], q[3] = s[0];
    const float norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int c = 0; c < 4; ++c) q[c] /= norm;
    if (k >= stride) {
      const float* p = out.data() + 4 * (k - stride);
      if (p[0] * q[0] + p[1] * q[1] + p[2] * q[2] + p[3] * q[3] < 0)
        for (int c = 0; c < 4; ++c) q[c] = -q[c];
    }
  }
  return out;
}

// Track of the root-level transforms (pelvis, object) moved into glTF's frame.
void to_gltf_frame(std::vector<float>& rotations, std::vector<float>& translations) {
  for (size_t k = 0; k < rotations.size(); k += 9) {
    float r[9];
    mat3_mul(r, geometry::kGltfFrame, rotations.data() + k);
    std::copy(r, r + 9, rotations.begin() + static_cast<std::ptrdiff_t>(k));
  }
  for (size_t k = 0; k < translations.size(); k += 3) {
    const float x = translations[k], y = translations[k + 1], z = translations[k + 2];
    for (int i = 0; i < 3; ++i)
      translations[k + i] = geometry::kGltfFrame[3 * i] * x + geometry::kGltfFrame[3 * i + 1] * y +
                            geometry::kGltfFrame[3 * i + 2] * z;
  }
}

// Static meshes keep their world vertices; their node carries the change of frame.
void add_statics(GlbBuilder& g, const std::vector<StaticMesh>& statics, std::vector<int>& roots) {
  if (statics.empty()) return;
  tinygltf::Model& m = g.model;
  const std::vector<float> q = gltf_quaternions(std::vector<float>(geometry::kGltfFrame, geometry::kGltfFrame + 9), 1, 1);
  for (const StaticMesh& st : statics) {
    st.mesh.validate();
    tinygltf::Node n;
    n.name = st.name;
    n.mesh = g.mesh(st.name.c_str(), st.mesh.vertices, st.mesh.faces,
                    g.material(st.name.c_str(), {st.color[0], st.color[1], st.color[2], st.color[3]}, 0.8), nullptr);
    n.rotation = {q[0], q[1], q[2], q[3]};
    m.nodes.push_back(n);
    roots.push_back(static_cast<int>(m.nodes.size()) - 1);
  }
}

// The model as GLB bytes, `roots` its one scene.
std::vector<uint8_t> serialise(GlbBuilder& g, const std::vector<int>& roots) {
  tinygltf::Model& m = g.model;
  tinygltf::Scene scene;
  scene.nodes = roots;
  m.scenes.push_back(scene);
  m.defaultScene = 0;
  m.buffers[0].data.resize((m.buffers[0].data.size() + 3) / 4 * 4, 0);
  std::ostringstream os;
  tinygltf::TinyGLTF writer;
  HOI_CHECK(writer.WriteGltfSceneToStream(&m, os, /*prettyPrint=*/false, /*writeBinary=*/true) && os.good(),
            "GLB: tinygltf could not serialise the model");
  const std::string s = os.str();
  return std::vector<uint8_t>(s.begin(), s.end());
}

}  // namespace

SkinAttributes top4_skin(const body::BodyModel& body) {
  const int64_t V = body.num_vertices();
  SkinAttributes s{std::vector<uint8_t>(V * 4, 0), std::vector<float>(V * 4, 0.f)};
  std::vector<std::pair<double, int32_t>> infl;
  for (int64_t v = 0; v < V; ++v) {
    infl.clear();
    for (int32_t k = body.skin_offsets[v]; k < body.skin_offsets[v + 1]; ++k)
      if (body.skin_weights[k] > 0) infl.push_back({body.skin_weights[k], body.skin_joints[k]});
    // Strongest first; ties by joint id so the result does not depend on the input order.
    std::sort(infl.begin(), infl.end(),
              [](auto& a, auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
    const size_t n = std::min<size_t>(4, infl.size());
    HOI_CHECK(n > 0, "GLB: vertex ", v, " has no skinning weight");
    double total = 0;
    for (size_t i = 0; i < n; ++i) total += infl[i].first;
    float others = 0;
    for (size_t i = 1; i < n; ++i) {
      s.weights[4 * v + i] = static_cast<float>(infl[i].first / total);
      others += s.weights[4 * v + i];
    }
    // glTF-Validator sums in float32 in slot order; this makes the sum exactly 1 (up to one ulp).
    s.weights[4 * v] = 1.0f - others;
    for (size_t i = 0; i < n; ++i) s.joints[4 * v + i] = static_cast<uint8_t>(infl[i].second);
  }
  return s;
}

std::vector<uint8_t> encode_glb(const body::BodyModel& body, const Animation& anim,
                                const geometry::Mesh* object_mesh, const std::vector<StaticMesh>& statics,
                                const geometry::Appearance* object_look) {
  body.validate();
  anim.validate();
  HOI_CHECK(!anim.has_object() || object_mesh,
            "GLB: the animation has an object but no object mesh was given");
  const int64_t F = anim.frames, J = body::kJoints;
  GlbBuilder g;
  tinygltf::Model& m = g.model;

  const SkinAttributes skin = top4_skin(body);
  const int skin_material = g.material("skin", {0.80, 0.62, 0.52, 1.0}, 0.7);
  const int body_mesh = g.mesh("body", body.rest_vertices, body.faces, skin_material, &skin);

  // Nodes: 0 = the skinned body (a scene root, never transformed), 1..52 = joints, then the object.
  tinygltf::Node body_node;
  body_node.name = "body";
  body_node.mesh = body_mesh;
  body_node.skin = 0;
  m.nodes.push_back(body_node);
  const float* rj = body.rest_joints.data();
  for (int j = 0; j < J; ++j) {
    tinygltf::Node n;
    n.name = std::string(body::kJointNames[j]);
    const int p = body::kParents[j];
    for (int c = 0; c < 3; ++c)
      n.translation.push_back(p < 0 ? rj[3 * j + c] : rj[3 * j + c] - rj[3 * p + c]);
    m.nodes.push_back(n);
  }
  for (int j = 1; j < J; ++j) m.nodes[1 + body::kParents[j]].children.push_back(1 + j);

  // Inverse bind matrices: translate(-J_j), column-major.
  std::vector<float> ibm(J * 16, 0.f);
  for (int j = 0; j < J; ++j) {
    float* b = ibm.data() + 16 * j;
    b[0] = b[5] = b[10] = b[15] = 1.f;
    for (int c = 0; c < 3; ++c) b[12 + c] = -rj[3 * j + c];
  }
  tinygltf::Skin sk;
  sk.name = "body";
  for (int j = 0; j < J; ++j) sk.joints.push_back(1 + j);
  sk.skeleton = 1;
  sk.inverseBindMatrices = g.accessor(ibm.data(), ibm.size() * sizeof(float), TINYGLTF_COMPONENT_TYPE_FLOAT,
                                      TINYGLTF_TYPE_MAT4, J, 0);
  m.skins.push_back(sk);

  // Animation: one time accessor shared by every sampler.
  tinygltf::Animation a;
  a.name = "interaction";
  std::vector<float> times(F);
  for (int64_t k = 0; k < F; ++k) times[k] = static_cast<float>(static_cast<double>(k) / anim.fps);
  const int time = g.floats(times, 1, TINYGLTF_TYPE_SCALAR, 0, true);

  std::vector<float> local = anim.local_rotations, root_t = anim.root_translation;
  std::vector<float> root_r(F * 9);
  for (int64_t k = 0; k < F; ++k) std::copy_n(local.data() + k * J * 9, 9, root_r.data() + k * 9);
  to_gltf_frame(root_r, root_t);
  for (int64_t k = 0; k < F; ++k) std::copy_n(root_r.data() + k * 9, 9, local.data() + k * J * 9);
  const std::vector<float> quats = gltf_quaternions(local, F * J, J);
  for (int j = 0; j < J; ++j) {
    std::vector<float> track(F * 4);
    for (int64_t k = 0; k < F; ++k) std::copy_n(quats.data() + (k * J + j) * 4, 4, track.data() + k * 4);
    g.channel(a, time, g.floats(track, 4, TINYGLTF_TYPE_VEC4, 0, false), 1 + j, "rotation");
  }
  g.channel(a, time, g.floats(root_t, 3, TINYGLTF_TYPE_VEC3, 0, false), 1, "translation");

  std::vector<int> roots = {0, 1};
  if (object_mesh) {
    object_mesh->validate();
    const auto plain = [&g] { return g.material("object", {0.35, 0.55, 0.85, 1.0}, 0.5); };
    tinygltf::Node n;
    n.name = anim.object_name.empty() ? "object" : anim.object_name;
    n.mesh = object_look && !object_look->empty()
                 ? g.mesh("object", *object_look, plain)
                 : g.mesh("object", object_mesh->vertices, object_mesh->faces, plain(), nullptr);
    m.nodes.push_back(n);
    const int node = static_cast<int>(m.nodes.size()) - 1;
    roots.push_back(node);
    if (anim.has_object()) {
      std::vector<float> r = anim.object_rotation, t = anim.object_translation;
      to_gltf_frame(r, t);
      g.channel(a, time, g.floats(gltf_quaternions(r, F, 1), 4, TINYGLTF_TYPE_VEC4, 0, false), node,
                "rotation");
      g.channel(a, time, g.floats(t, 3, TINYGLTF_TYPE_VEC3, 0, false), node, "translation");
    }
  }
  add_statics(g, statics, roots);
  m.animations.push_back(a);
  return serialise(g, roots);
}

std::vector<uint8_t> encode_static_glb(const std::vector<StaticMesh>& statics) {
  GlbBuilder g;
  std::vector<int> roots;
  add_statics(g, statics, roots);
  return serialise(g, roots);
}

void write_glb(const std::string& path, const body::BodyModel& body, const Animation& anim,
               const geometry::Mesh* object_mesh, const std::vector<StaticMesh>& statics) {
  const std::vector<uint8_t> bytes = encode_glb(body, anim, object_mesh, statics);
  nn::write_file_atomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

}  // namespace hoidini::api
