// make_body: generates the built-in body asset (assets/body/builtin_body.safetensors).
//
//   make_body OUT.safetensors
//
// Deterministic: the same source gives the same bytes (tests/unit/test_builtin_body.cpp checks it).
// The body: a signed-distance shape (tools/body_gen/shape.cpp) extracted, simplified and rigged.
#include <chrono>
#include <cstdio>
#include <string>

#include "body/body_io.h"
#include "body_gen/build_mesh.h"
#include "body_gen/rig.h"
#include "nn/check.h"

int main(int argc, char** argv) {
  if (argc != 2 || argv[1][0] == '-') {
    std::fprintf(stderr, "usage: make_body OUT.safetensors\n");
    return 2;
  }
  try {
    using namespace hoidini;
    const auto t0 = std::chrono::steady_clock::now();
    const body_gen::BodyShape shape;
    const body::BodyModel model = body_gen::rig_body(shape, body_gen::build_rest_mesh(shape));
    std::string anchor_order;
    for (const char* n : body_gen::kAnchorNames) {
      if (!anchor_order.empty()) anchor_order += ',';
      anchor_order += n;
    }
    body::save_body_model(model, argv[1], {{"generator", "tools/make_body"}, {"anchor_order", anchor_order}});
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "make_body: %lld vertices, %lld faces, hand meshes %zu + %zu faces, %.1f s -> %s\n",
                 static_cast<long long>(model.num_vertices()), static_cast<long long>(model.num_faces()),
                 model.hands[0].faces.size() / 3, model.hands[1].faces.size() / 3, s, argv[1]);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "make_body: %s\n", e.what());
    return 1;
  }
}
