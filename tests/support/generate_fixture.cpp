#include "support/generate_fixture.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "nn/init.h"
#include "nn/model_file.h"
#include "repr/features.h"
#include "repr/normalizer.h"
#include "support/cphoi_fixture.h"
#include "support/twin.h"

namespace hoidini::test {

nn::CphoiConfig tiny_generate_config() {
  nn::CphoiConfig c = tiny_cphoi_config();
  const nn::CphoiConfig paper = nn::CphoiConfig::paper();
  c.n_feats = repr::kFeatureDim;
  c.context_len = paper.context_len;
  c.pred_len = paper.pred_len;
  c.diffusion_steps = paper.diffusion_steps;
  c.n_points = 64;
  // Radii for objects of 5-30 cm (the library's), not the fixture's spheres.
  c.pointnet.sa1_radius = paper.pointnet.sa1_radius;
  c.pointnet.sa2_radius = paper.pointnet.sa2_radius;
  return c;
}

void write_tiny_model(const std::string& path, uint64_t seed, const nn::CphoiConfig& cfg) {
  nn::ParamStore<float> params(nn::cphoi_layout(cfg));
  nn::init_default(params, seed);
  nn::SafeTensorsWriter w;
  repr::Normalizer(std::vector<float>(repr::kFeatureDim, 0.f), std::vector<float>(repr::kFeatureDim, 1.f))
      .write_to(w);
  nn::write_model(path, cfg, params, {{"purpose", "test fixture (random weights)"}}, std::move(w));
}

std::string fnv1a64_of_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  uint64_t h = 0xcbf29ce484222325ull;
  for (auto it = std::istreambuf_iterator<char>(in); it != std::istreambuf_iterator<char>(); ++it)
    h = (h ^ static_cast<unsigned char>(*it)) * 0x100000001b3ull;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::string fresh_dir(const std::string& prefix, const std::string& name) {
  namespace fs = std::filesystem;
  const std::string dir =
      work_dir(prefix + "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name()) + "/" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<std::string> files_in(const std::string& dir) {
  namespace fs = std::filesystem;
  std::vector<std::string> out;
  if (fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace hoidini::test
