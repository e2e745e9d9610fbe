#include "geometry/simplify.h"

#include <meshoptimizer.h>

#include <vector>

#include "geometry/clean.h"
#include "nn/check.h"

namespace hoidini::geometry {

SimplifyResult simplify(const Mesh& m, int64_t target_faces, const SimplifyOptions& options) {
  HOI_CHECK(target_faces >= 1, "simplify: target face count ", target_faces, " < 1");
  m.validate();
  SimplifyResult r;
  r.mesh = m;
  clean(r.mesh);
  r.faces_before = r.faces_after = r.mesh.num_faces();
  if (target_faces >= r.faces_before) return r;

  const std::vector<unsigned> in(r.mesh.faces.begin(), r.mesh.faces.end());
  std::vector<unsigned> out(in.size());
  const unsigned flags = options.lock_border ? unsigned{meshopt_SimplifyLockBorder} : 0u;
  const size_t n = meshopt_simplify(out.data(), in.data(), in.size(), r.mesh.vertices.data(),
                                    r.mesh.num_vertices(), 3 * sizeof(float), 3 * target_faces,
                                    options.max_relative_error, flags, &r.relative_error);
  r.absolute_error = r.relative_error *
                     meshopt_simplifyScale(r.mesh.vertices.data(), r.mesh.num_vertices(), 3 * sizeof(float));
  r.mesh.faces.assign(out.begin(), out.begin() + n);
  clean(r.mesh);  // drops the vertices the collapses left unused
  r.faces_after = r.mesh.num_faces();
  return r;
}

}  // namespace hoidini::geometry
