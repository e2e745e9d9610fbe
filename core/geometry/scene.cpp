#include "geometry/scene.h"

#include <embree3/rtcore.h>

#include <cmath>
#include <cstring>

#include "geometry/closest_triangle.h"
#include "nn/check.h"

namespace hoidini::geometry {

namespace {

// One Embree device for the process: a device owns a thread pool, so one per scene would be waste.
class Device {
 public:
  static RTCDevice get() {
    static Device d;
    return d.device_;
  }

 private:
  Device() : device_(rtcNewDevice("verbose=0")) {
    HOI_CHECK(device_ != nullptr, "Embree: cannot create a device (error ", rtcGetDeviceError(nullptr), ")");
  }
  ~Device() { rtcReleaseDevice(device_); }
  RTCDevice device_;
};

void check_device(RTCDevice d, const char* what) {
  const RTCError e = rtcGetDeviceError(d);
  HOI_CHECK(e == RTC_ERROR_NONE, "Embree: ", what, " failed (error ", static_cast<int>(e), ")");
}

std::array<Vec3f, 3> make_directions() {
  // Mutually orthogonal, so that one crack cannot mislead two of them, and skewed (every
  // component between 0.31 and 0.68) so that no ray runs along an axis-aligned face or edge.
  const Vec3d raw[3] = {{-0.6582, -0.3430, -0.6701}, {0.6713, -0.6703, -0.3163}, {-0.3407, -0.6581, 0.6715}};
  std::array<Vec3f, 3> out;
  for (int i = 0; i < 3; ++i) {
    const Vec3d u = normalized(raw[i]);
    out[i] = {static_cast<float>(u[0]), static_cast<float>(u[1]), static_cast<float>(u[2])};
  }
  return out;
}

// Parallel batches only when there is enough work to repay the fork.
constexpr int64_t kParallelMin = 64;

}  // namespace

struct Scene::Impl {
  Mesh mesh;
  std::vector<float> normals;
  RTCScene scene = nullptr;

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
  }
};

namespace {

struct QueryState {
  const Mesh* mesh;
  Vec3d p;
  ClosestPoint* best;
};

bool closest_callback(RTCPointQueryFunctionArguments* args) {
  auto* s = static_cast<QueryState*>(args->userPtr);
  const int32_t* t = s->mesh->face(args->primID);
  const TrianglePoint q = closest_on_triangle(s->p, to_d(s->mesh->vertex(t[0])), to_d(s->mesh->vertex(t[1])),
                                              to_d(s->mesh->vertex(t[2])));
  const Vec3d d = s->p - q.point;
  const double d2 = dot(d, d);
  if (!(d2 < s->best->sq_dist)) return false;
  ClosestPoint& out = *s->best;
  for (int k = 0; k < 3; ++k) {
    out.point[k] = static_cast<float>(q.point[k]);
    out.bary[k] = static_cast<float>(q.bary[k]);
  }
  out.face = static_cast<int32_t>(args->primID);
  out.sq_dist = static_cast<float>(d2);
  args->query->radius = static_cast<float>(std::sqrt(d2));  // shrinks the search to nearer nodes
  return true;
}

}  // namespace

Scene::Scene(Mesh mesh) : impl_(std::make_unique<Impl>()) {
  mesh.validate();
  HOI_CHECK(mesh.num_faces() > 0, "Scene: the mesh has no faces");
  impl_->mesh = std::move(mesh);
  const Mesh& m = impl_->mesh;
  impl_->normals = geometry::face_normals(m);

  const RTCDevice dev = Device::get();
  impl_->scene = rtcNewScene(dev);
  check_device(dev, "rtcNewScene");
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);          // watertight traversal: no leaks at edges
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);  // built once, queried many times
  RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
  check_device(dev, "rtcNewGeometry");
  rtcAttachGeometry(impl_->scene, g);
  rtcReleaseGeometry(g);  // the scene owns it now, and releases it with itself
  // New (Embree-owned) buffers are padded for the 16-byte loads Embree does on the last vertex.
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), m.num_vertices()));
  auto* f = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                           3 * sizeof(uint32_t), m.num_faces()));
  check_device(dev, "rtcSetNewGeometryBuffer");
  HOI_CHECK(v && f, "Embree: cannot allocate buffers for ", m.num_vertices(), " vertices, ", m.num_faces(),
            " faces");
  std::memcpy(v, m.vertices.data(), m.vertices.size() * sizeof(float));
  std::memcpy(f, m.faces.data(), m.faces.size() * sizeof(int32_t));
  rtcCommitGeometry(g);
  rtcCommitScene(impl_->scene);
  check_device(dev, "building the scene");
}

Scene::~Scene() = default;
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;

const Mesh& Scene::mesh() const {
  return impl_->mesh;
}
const std::vector<float>& Scene::face_normals() const {
  return impl_->normals;
}

const std::array<Vec3f, 3>& Scene::inside_directions() {
  static const std::array<Vec3f, 3> d = make_directions();
  return d;
}

RayHit Scene::first_hit(const Vec3f& origin, const Vec3f& dir, float t_max) const {
  const Vec3d u = normalized({dir[0], dir[1], dir[2]});
  HOI_CHECK(dot(u, u) > 0, "Scene::first_hit: zero direction");
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh{};
  rh.ray.org_x = origin[0], rh.ray.org_y = origin[1], rh.ray.org_z = origin[2];
  rh.ray.dir_x = static_cast<float>(u[0]), rh.ray.dir_y = static_cast<float>(u[1]);
  rh.ray.dir_z = static_cast<float>(u[2]);
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = t_max;
  rh.ray.mask = 0xFFFFFFFFu;  // Debian's Embree has RAY_MASK on: a zero mask misses everything
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &ctx, &rh);
  RayHit r;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    r.hit = true;
    r.t = rh.ray.tfar;
    r.face = static_cast<int32_t>(rh.hit.primID);
  }
  return r;
}

bool Scene::ray_says_inside(const Vec3f& p, const Vec3f& dir) const {
  const RayHit h = first_hit(p, dir);
  if (!h.hit) return false;
  const float* n = impl_->normals.data() + 3 * h.face;
  return dir[0] * n[0] + dir[1] * n[1] + dir[2] * n[2] > 0.0f;
}

bool Scene::inside(const Vec3f& p) const {
  const auto& d = inside_directions();
  const bool a = ray_says_inside(p, d[0]), b = ray_says_inside(p, d[1]);
  return a == b ? a : ray_says_inside(p, d[2]);
}

ClosestPoint Scene::closest_point(const Vec3f& p) const {
  ClosestPoint best;
  QueryState s{&impl_->mesh, {p[0], p[1], p[2]}, &best};
  RTCPointQuery q;
  q.x = p[0], q.y = p[1], q.z = p[2];
  q.time = 0.0f;
  q.radius = std::numeric_limits<float>::infinity();
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  rtcPointQuery(impl_->scene, &q, &ctx, closest_callback, &s);
  return best;
}

float Scene::signed_distance(const Vec3f& p) const {
  const float d = std::sqrt(closest_point(p).sq_dist);
  return inside(p) ? -d : d;
}

namespace {
Vec3f point_of(nn::CView<float> points, int64_t i) {
  return {points[3 * i], points[3 * i + 1], points[3 * i + 2]};
}
void check_batch(nn::CView<float> points, int64_t out_n, const char* what) {
  HOI_CHECK(points.shape.rank == 2 && points.shape[1] == 3, what, ": points must be [N, 3], got ",
            points.shape.str());
  HOI_CHECK(out_n == points.shape[0], what, ": ", points.shape[0], " points but room for ", out_n,
            " results");
}
}  // namespace

void Scene::inside(nn::CView<float> points, nn::View<uint8_t> out) const {
  check_batch(points, out.numel(), "Scene::inside");
  const int64_t n = out.numel();
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (int64_t i = 0; i < n; ++i) out[i] = inside(point_of(points, i)) ? 1 : 0;
}

void Scene::closest_points(nn::CView<float> points, nn::View<ClosestPoint> out) const {
  check_batch(points, out.numel(), "Scene::closest_points");
  const int64_t n = out.numel();
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (int64_t i = 0; i < n; ++i) out[i] = closest_point(point_of(points, i));
}

void Scene::signed_distances(nn::CView<float> points, nn::View<float> out) const {
  check_batch(points, out.numel(), "Scene::signed_distances");
  const int64_t n = out.numel();
#pragma omp parallel for schedule(static) if (n >= kParallelMin)
  for (int64_t i = 0; i < n; ++i) out[i] = signed_distance(point_of(points, i));
}

}  // namespace hoidini::geometry
