// Watertightness: a closed, consistently oriented, manifold surface has every edge shared by
// exactly two faces that traverse it in opposite directions. The inside test (scene.h) and the
// signed volume are only meaningful on such a mesh.
#pragma once

#include <cstdint>
#include <string>

#include "geometry/mesh.h"

namespace hoidini::geometry {

struct EdgeReport {
  int64_t edges = 0;               // distinct undirected edges
  int64_t boundary_edges = 0;      // in one face only: a hole
  int64_t non_manifold_edges = 0;  // in three or more faces
  int64_t misoriented_edges = 0;   // in two faces that traverse it the same way: flipped faces
  int64_t degenerate_faces = 0;    // a vertex repeated; their edges are not counted
  bool watertight() const {
    return boundary_edges == 0 && non_manifold_edges == 0 && misoriented_edges == 0 && degenerate_faces == 0;
  }
  std::string str() const;  // one line, for error messages and logs
};

EdgeReport check_edges(const Mesh& m);

}  // namespace hoidini::geometry
