#include "losses/body_object.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include "body/kinematics.h"
#include "body/skeleton.h"
#include "geometry/scene.h"
#include "nn/check.h"

namespace hoidini::losses {

namespace {

using body::kJoints;
using Eigen::Vector3d;

double quantile(std::vector<double> v, double q) {
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

// The capsule of the rest vertices `pts` (at least 2).
BodyCapsule fit_capsule(int joint, const std::vector<Vector3d>& pts) {
  Vector3d mean = Vector3d::Zero();
  for (const Vector3d& p : pts) mean += p;
  mean /= double(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Vector3d& p : pts) cov += (p - mean) * (p - mean).transpose();
  const Vector3d u = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(2);  // largest
  std::vector<double> along, across;
  for (const Vector3d& p : pts) {
    const double s = (p - mean).dot(u);
    along.push_back(s);
    across.push_back((p - mean - s * u).norm());
  }
  // The radius: the smallest over kCapsuleSlices slices along the axis of the quantile of their
  // vertices' distances (a limb tapers: one quantile of them all pokes out at the thin end).
  const double s0 = quantile(along, 0.05), s1 = quantile(along, 0.95);
  std::vector<std::vector<double>> slices(kCapsuleSlices);
  for (size_t i = 0; i < pts.size(); ++i) {
    const double k = std::floor((along[i] - s0) / (s1 - s0) * kCapsuleSlices);
    if (k >= 0 && k < kCapsuleSlices) slices[size_t(k)].push_back(across[i]);
  }
  BodyCapsule c;
  c.joint = joint;
  c.radius = quantile(across, kCapsuleRadiusQuantile);
  for (const std::vector<double>& slice : slices)
    if (slice.size() >= 5) c.radius = std::min(c.radius, quantile(slice, kCapsuleRadiusQuantile));
  double lo = s0 + c.radius, hi = s1 - c.radius;
  if (lo > hi) lo = hi = 0.5 * (lo + hi);
  for (int k = 0; k < 3; ++k) c.a[k] = mean[k] + lo * u[k], c.b[k] = mean[k] + hi * u[k];
  return c;
}

// Whether the part is round: the sphere about the vertices' mean through the nearest of them holds
// more than their capsule c.
bool round_part(const BodyCapsule& c, const std::vector<Vector3d>& pts) {
  Vector3d mean = Vector3d::Zero();
  for (const Vector3d& p : pts) mean += p;
  mean /= double(pts.size());
  double r = std::numeric_limits<double>::infinity();
  for (const Vector3d& p : pts) r = std::min(r, (p - mean).norm());
  const double length =
      (Eigen::Map<const Vector3d>(c.b.data()) - Eigen::Map<const Vector3d>(c.a.data())).norm();
  return r * r * r > c.radius * c.radius * (c.radius + 0.75 * length);
}

// A round part's spheres: centres on a kSphereGrid grid over its vertices' bounds, inside the body,
// each as large as the body's surface allows less kSphereClearance and touching the part's own
// faces; chosen greedily, each the one that brings the most of the part's vertices within
// kSphereCover of a sphere, until kMaxSpheres or no vertex is left.
std::vector<BodyCapsule> fit_spheres(int joint, const std::vector<Vector3d>& pts,
                                     const body::BodyModel& model, const geometry::Scene& body) {
  Vector3d lo = Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Vector3d& p : pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  std::vector<std::pair<Vector3d, double>> candidates;  // centre, radius
  for (double x = lo[0]; x <= hi[0]; x += kSphereGrid)
    for (double y = lo[1]; y <= hi[1]; y += kSphereGrid)
      for (double z = lo[2]; z <= hi[2]; z += kSphereGrid) {
        const geometry::Vec3f p{float(x), float(y), float(z)};
        if (!body.inside(p)) continue;
        const geometry::ClosestPoint q = body.closest_point(p);
        const double r = std::sqrt(double(q.sq_dist)) - kSphereClearance;
        if (r >= kSphereMinRadius && body::dominant_joint(model, body.mesh().faces[3 * q.face]) == joint)
          candidates.emplace_back(Vector3d(x, y, z), r);
      }
  std::vector<bool> covered(pts.size(), false);
  std::vector<BodyCapsule> out;
  while (static_cast<int>(out.size()) < kMaxSpheres) {
    size_t best = 0, best_gain = 0;
    for (size_t i = 0; i < candidates.size(); ++i) {
      size_t gain = 0;
      for (size_t v = 0; v < pts.size(); ++v)
        gain += !covered[v] && (pts[v] - candidates[i].first).norm() <= candidates[i].second + kSphereCover;
      if (gain > best_gain) best = i, best_gain = gain;
    }
    if (best_gain == 0) break;
    const auto& [centre, r] = candidates[best];
    for (size_t v = 0; v < pts.size(); ++v)
      covered[v] = covered[v] || (pts[v] - centre).norm() <= r + kSphereCover;
    BodyCapsule c;
    c.joint = joint, c.radius = r;
    for (int k = 0; k < 3; ++k) c.a[k] = c.b[k] = centre[k];
    out.push_back(c);
  }
  return out;
}

// The capsule's ends posed with its bone (body::pose_on_bone), as Eigen vectors.
template <class T>
Vector3d pose_end(const std::array<double, 3>& c, const T* joint, const T* grot, const float* rest) {
  const std::array<double, 3> e = body::pose_on_bone(c, joint, grot, rest);
  return {e[0], e[1], e[2]};
}

// The closest point of the segment a + t e, t in [0, 1], to x: its t (ee = |e|^2).
double along_segment(const Vector3d& x, const Vector3d& a, const Vector3d& e, double ee) {
  return ee > 0 ? std::clamp((x - a).dot(e) / ee, 0.0, 1.0) : 0.0;
}
double segment_distance(const Vector3d& x, const Vector3d& a, const Vector3d& e, double ee) {
  return (x - a - along_segment(x, a, e, ee) * e).norm();
}

// A sphere holding the n points (the centre of their bounding box, its half diagonal).
struct Sphere {
  Vector3d centre;
  double radius = 0;
};
template <class T>
Sphere bounding_sphere(const T* x, int64_t n) {
  Vector3d lo = Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int64_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k)
      lo[k] = std::min(lo[k], double(x[3 * i + k])), hi[k] = std::max(hi[k], double(x[3 * i + k]));
  return {0.5 * (lo + hi), 0.5 * (hi - lo).norm()};
}

}  // namespace

std::vector<BodyCapsule> body_capsules(const body::BodyModel& model) {
  std::vector<BodyCapsule> out;
  std::optional<geometry::Scene> body;  // the rest mesh, for a round part's spheres
  for (int joint : kCapsuleJoints) {
    std::vector<Vector3d> pts;
    for (int64_t v = 0; v < model.num_vertices(); ++v)
      if (body::dominant_joint(model, v) == joint) {
        const float* p = model.rest_vertices.data() + 3 * v;
        pts.emplace_back(p[0], p[1], p[2]);
      }
    if (pts.size() < 20) continue;
    const BodyCapsule c = fit_capsule(joint, pts);
    if (!round_part(c, pts)) {
      out.push_back(c);
      continue;
    }
    if (!body) body.emplace(geometry::Mesh{model.rest_vertices, model.faces});
    const std::vector<BodyCapsule> spheres = fit_spheres(joint, pts, model, *body);
    if (spheres.empty()) out.push_back(c);  // no grid point deep enough: the capsule still holds
    out.insert(out.end(), spheres.begin(), spheres.end());
  }
  return out;
}

template <class T>
void object_in_body(View<T> loss, View<T> d_joints, View<T> d_grot, View<T> d_points, CView<T> joints,
                    CView<T> grot, CView<float> rest_joints, CView<T> points,
                    const std::vector<BodyCapsule>& capsules, T grad_scale) {
  const BatchFrames bf = batch_frames(joints.shape, {kJoints, 3}, "object_in_body joints");
  const int64_t B = bf.batch, F = bf.frames;
  check_shape(grot.shape, {B, F, kJoints, 9}, "object_in_body rotations");
  check_shape(rest_joints.shape, {kJoints, 3}, "object_in_body rest joints");
  HOI_CHECK(points.shape.rank == 4 && points.shape[0] == B && points.shape[1] == F && points.shape[3] == 3,
            "object_in_body: points must be [", B, ", ", F, ", N, 3], got ", points.shape.str());
  check_shape(loss.shape, {B}, "object_in_body loss");
  if (!d_joints.empty()) check_shape(d_joints.shape, joints.shape, "object_in_body d_joints");
  if (!d_grot.empty()) check_shape(d_grot.shape, grot.shape, "object_in_body d_grot");
  if (!d_points.empty()) check_shape(d_points.shape, points.shape, "object_in_body d_points");
  const int64_t N = points.shape[2];
  std::vector<int64_t> inside;
  std::vector<Vector3d> unit;  // per inside point: (x - q) / d
  std::vector<double> along;   // per inside point: t
  for (int64_t b = 0; b < B; ++b) {
    double sum = 0;
    for (int64_t f = 0; f < F; ++f) {
      const int64_t bf_ = b * F + f;
      const T* x0 = points.data + bf_ * N * 3;
      const Sphere bound = bounding_sphere(x0, N);
      for (const BodyCapsule& cap : capsules) {
        const float* rest = rest_joints.data + 3 * cap.joint;
        const T* jp = joints.data + (bf_ * kJoints + cap.joint) * 3;
        const T* gp = grot.data + (bf_ * kJoints + cap.joint) * 9;
        const Vector3d a = pose_end(cap.a, jp, gp, rest), e = pose_end(cap.b, jp, gp, rest) - a;
        const double ee = e.squaredNorm();
        if (segment_distance(bound.centre, a, e, ee) > cap.radius + bound.radius)
          continue;  // no point inside
        inside.clear(), unit.clear(), along.clear();
        double depth = 0;
        for (int64_t n = 0; n < N; ++n) {
          const Vector3d x(double(x0[3 * n]), double(x0[3 * n + 1]), double(x0[3 * n + 2]));
          const double t = along_segment(x, a, e, ee);
          const Vector3d r = x - a - t * e;
          const double d = r.norm();
          if (!(d < cap.radius) || d <= 0) continue;
          depth += cap.radius - d;
          inside.push_back(n), unit.push_back(r / d), along.push_back(t);
        }
        if (inside.empty()) continue;
        const double n_in = double(inside.size());
        sum += depth / n_in;
        // d(r - d)/dx = -u; to the ends (the closest point's t frozen or clamped): u (1 - t) and u t.
        const double g = double(grad_scale) / (n_in * double(F));
        Vector3d ga = Vector3d::Zero(), gb = Vector3d::Zero();
        for (size_t i = 0; i < inside.size(); ++i) {
          ga += g * (1 - along[i]) * unit[i], gb += g * along[i] * unit[i];
          if (!d_points.empty())
            for (int k = 0; k < 3; ++k) d_points.data[(bf_ * N + inside[i]) * 3 + k] -= T(g * unit[i][k]);
        }
        T* dj = d_joints.empty() ? nullptr : d_joints.data + (bf_ * kJoints + cap.joint) * 3;
        T* dg = d_grot.empty() ? nullptr : d_grot.data + (bf_ * kJoints + cap.joint) * 9;
        body::pose_on_bone_backward({ga[0], ga[1], ga[2]}, cap.a, rest, dj, dg);
        body::pose_on_bone_backward({gb[0], gb[1], gb[2]}, cap.b, rest, dj, dg);
      }
    }
    loss[b] = T(sum / double(F));
  }
}

template void object_in_body<float>(View<float>, View<float>, View<float>, View<float>, CView<float>,
                                    CView<float>, CView<float>, CView<float>, const std::vector<BodyCapsule>&,
                                    float);
template void object_in_body<double>(View<double>, View<double>, View<double>, View<double>, CView<double>,
                                     CView<double>, CView<float>, CView<double>,
                                     const std::vector<BodyCapsule>&, double);

}  // namespace hoidini::losses
