// The built-in body's rest surface: the shape's field extracted on a grid that is fine around the
// hands, simplified to a few thousand vertices (finer on the hands and the face) and relaxed.
#pragma once

#include "body_gen/shape.h"
#include "body_gen/surface.h"

namespace hoidini::body_gen {

TriMesh build_rest_mesh(const BodyShape& shape);
// The longest edge the simplification leaves at a point of the rest body.
double target_edge(const BodyShape& shape, V3 p);

}  // namespace hoidini::body_gen
