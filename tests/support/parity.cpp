#include "support/parity.h"

namespace hoidini::test {

Tensor read_tensor(const nn::SafeTensorsFile& f, const std::string& name) {
  const auto& r = f.get(name);
  Tensor t;
  t.data = f.values<float>(name);
  HOI_CHECK(r.shape.size() <= nn::Shape::kMaxRank, name, ": rank ", r.shape.size(), " is over ",
            nn::Shape::kMaxRank);
  for (int64_t d : r.shape) t.shape.dims[t.shape.rank++] = d;
  return t;
}

std::vector<int64_t> read_ints(const nn::SafeTensorsFile& f, const std::string& name) {
  return f.values<int64_t>(name);
}

std::vector<uint8_t> read_mask(const nn::SafeTensorsFile& f, const std::string& name) {
  return f.values<uint8_t>(name);
}

Tensor zeros_like(const Tensor& t) {
  return {std::vector<float>(t.data.size(), 0.0f), t.shape};
}

nn::ParamStore<float> load_twin_params(const nn::SafeTensorsFile& f, const nn::ParamLayout& layout) {
  nn::ParamStore<float> p(layout);
  nn::load_params(f, p, {}, "param.");
  return p;
}

void expect_match(const nn::SafeTensorsFile& f, const std::string& name, const float* ours, int64_t n,
                  double tol) {
  const auto ref = f.values<float>(name);
  ASSERT_EQ(static_cast<int64_t>(ref.size()), n) << name << ": size differs from the twin's";
  const Diff d = diff(ours, ref.data(), n);
  EXPECT_LE(d.rel, tol) << name << ": " << d.str();
  std::printf("  %-48s %s\n", name.c_str(), d.str().c_str());
}

void expect_param_grads_match(const nn::SafeTensorsFile& f, const nn::GradStore<float>& grads, double tol) {
  const auto& entries = grads.layout().entries();
  for (size_t i = 0; i < entries.size(); ++i)
    if (entries[i].trainable) expect_match(f, "grad." + entries[i].name, grads.at(i), tol);
}

}  // namespace hoidini::test
