#include "dno/contact_refit.h"

#include <Eigen/Dense>
#include <algorithm>

#include "body/skeleton.h"
#include "losses/contact.h"
#include "nn/check.h"

namespace hoidini::dno {

using body::kAnchors;
using body::kAnchorsPerHand;

template <class T>
void refit_contact_points(nn::View<float> local_points, nn::CView<T> anchors, nn::CView<T> snapped,
                          nn::CView<T> contacts, nn::CView<T> rot, nn::CView<T> trans,
                          nn::CView<float> contact_vertices) {
  HOI_CHECK(contacts.shape.rank == 2 && contacts.shape[1] == kAnchors,
            "contact refit: contacts must be [R, 60], got ", contacts.shape.str());
  const int64_t R = contacts.shape[0];
  nn::check_shape(local_points.shape, nn::Shape{R, kAnchors, 3}, "contact refit local points");
  nn::check_shape(anchors.shape, nn::Shape{R, kAnchors, 3}, "contact refit anchors");
  const bool fit = !snapped.empty();
  if (fit) nn::check_shape(snapped.shape, nn::Shape{R, kAnchors, 3}, "contact refit snapped targets");
  nn::check_shape(rot.shape, nn::Shape{R, 3, 3}, "contact refit object rotations");
  nn::check_shape(trans.shape, nn::Shape{R, 3}, "contact refit object translations");
  HOI_CHECK(
      contact_vertices.shape.rank == 2 && contact_vertices.shape[1] == 3 && contact_vertices.shape[0] > 0,
      "contact refit: contact vertices must be [M, 3], got ", contact_vertices.shape.str());
  using Vec = Eigen::Vector3d;
  const auto point = [](const T* p) { return Vec(double(p[0]), double(p[1]), double(p[2])); };
#pragma omp parallel for schedule(dynamic)
  for (int64_t r = 0; r < R; ++r) {
    for (int hand = 0; hand < 2; ++hand) {
      int active[kAnchorsPerHand], n = 0;
      Vec src[kAnchorsPerHand], dst[kAnchorsPerHand];  // the active anchors and their snapped targets
      for (int k = 0; k < kAnchorsPerHand; ++k) {
        const int64_t a = r * kAnchors + hand * kAnchorsPerHand + k;
        if (!(contacts.data[a] > T(losses::kContactThreshold))) continue;
        src[n] = point(anchors.data + 3 * a), dst[n] = fit ? point(snapped.data + 3 * a) : src[n];
        active[n++] = int(a - r * kAnchors);
      }
      if (n == 0 || !fit) {  // no fit: the carried anchors are the anchors
        for (int i = 0; i < n; ++i)
          std::copy_n(
              contact_vertices.data + 3 * losses::nearest_rest_vertex(src[i].data(), rot.data + 9 * r,
                                                                      trans.data + 3 * r, contact_vertices),
              3, local_points.data + 3 * (r * kAnchors + active[i]));
        continue;
      }
      Vec src_mean = Vec::Zero(), dst_mean = Vec::Zero();
      for (int i = 0; i < n; ++i) src_mean += src[i], dst_mean += dst[i];
      src_mean /= n, dst_mean /= n;
      Eigen::Matrix3d turn = Eigen::Matrix3d::Identity();
      if (n >= 3) {  // fewer points leave the rotation undetermined
        Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
        for (int i = 0; i < n; ++i) cov += (src[i] - src_mean) * (dst[i] - dst_mean).transpose();
        const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
        // Targets on a line (or snapped onto one vertex) leave the roll about it to the SVD's whim.
        if (svd.singularValues()(1) > 1e-2 * svd.singularValues()(0)) {
          Eigen::Matrix3d flip = Eigen::Matrix3d::Identity();
          flip(2, 2) =
              (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;  // no reflection
          turn = svd.matrixV() * flip * svd.matrixU().transpose();
        }
      }
      for (int i = 0; i < n; ++i) {
        const Vec carried = turn * (src[i] - src_mean) + dst_mean;
        const int64_t v = losses::nearest_rest_vertex(carried.data(), rot.data + 9 * r, trans.data + 3 * r,
                                                      contact_vertices);
        std::copy_n(contact_vertices.data + 3 * v, 3, local_points.data + 3 * (r * kAnchors + active[i]));
      }
    }
  }
}

template void refit_contact_points<float>(nn::View<float>, nn::CView<float>, nn::CView<float>,
                                          nn::CView<float>, nn::CView<float>, nn::CView<float>,
                                          nn::CView<float>);
template void refit_contact_points<double>(nn::View<float>, nn::CView<double>, nn::CView<double>,
                                           nn::CView<double>, nn::CView<double>, nn::CView<double>,
                                           nn::CView<float>);

}  // namespace hoidini::dno
