// The dataset format: sequences round-trip through their files, the index lists them by split, the
// motion views feed the feature encoder, and broken inputs are refused with the field named.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "body/rotations.h"
#include "data/sequence.h"
#include "support/errors.h"
#include "support/motion_fixture.h"
#include "support/train_fixture.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

TEST(Dataset, RoundTripIndexAndEncode) {
  const std::string dir = work_dir("dataset") + "/d1";
  std::filesystem::remove_all(dir);
  data::Dataset d = data::Dataset::create(dir);
  const data::Sequence a = sequence_from_motion(random_motion(40, 1), "seq_a"),
                       b = sequence_from_motion(random_motion(25, 2), "seq_b");
  d.add(a, "train");
  d.add(b, "val");
  d.write_index();
  const data::Dataset r = data::Dataset::open(dir);
  ASSERT_EQ(r.entries().size(), 2u);
  EXPECT_EQ(r.split("train").size(), 1u);
  EXPECT_EQ(r.split("val")[0].frames, 25);
  const data::Sequence back = r.load(r.entries()[0]);
  EXPECT_EQ(back.prompt, a.prompt);
  EXPECT_EQ(back.pose, a.pose);
  EXPECT_EQ(back.local_points, a.local_points);
  EXPECT_EQ(back.table, a.table);
  // A window of the stored motion encodes (axis-angle rotations are accepted).
  std::vector<float> feats(20 * repr::kFeatureDim);
  repr::encode<float>(nn::View<float>(feats.data(), {20, repr::kFeatureDim}), {}, back.motion(10, 20));
  for (float x : feats) ASSERT_TRUE(std::isfinite(x));
  EXPECT_TRUE(contains(error_of([&] { back.motion(30, 20); }), "frames [30, 50) outside [0, 40)"));
  EXPECT_TRUE(contains(error_of([&] { d.add(a, "train"); }), "added twice"));
  EXPECT_TRUE(contains(error_of([&] { d.add(b, "holdout"); }), "unknown split"));
}

TEST(Dataset, RefusesBrokenSequencesAndIndexes) {
  data::Sequence s = sequence_from_motion(random_motion(10, 3), "bad");
  s.joints.pop_back();
  EXPECT_TRUE(contains(error_of([&] { s.validate(); }), "joints has"));
  s = sequence_from_motion(random_motion(10, 3), "bad");
  s.trans[4] = NAN;
  EXPECT_TRUE(contains(error_of([&] { s.validate(); }), "trans has a non-finite value"));
  const std::string dir = work_dir("dataset") + "/broken";
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/index.json") << R"({"sequences": [{"id": "x", "file": "x.safetensors"}]})";
  EXPECT_TRUE(contains(error_of([&] { data::Dataset::open(dir); }), "entry 0"));
  std::ofstream(dir + "/index.json") << "[1, 2";
  EXPECT_TRUE(contains(error_of([&] { data::Dataset::open(dir); }), "not valid JSON"));
  EXPECT_TRUE(
      contains(error_of([&] { data::Dataset::open(dir + "/nowhere"); }), "cannot read the dataset index"));
}

}  // namespace
}  // namespace hoidini::test
