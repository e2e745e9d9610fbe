// `hoidini grab-import`: flattened GRAB sequences of several subjects become a dataset split by subject
// (s10 test, s9 validation, the rest train; lift left out), each sequence as the reader reads it;
// missing inputs fail with one line naming them.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "data/grab_import.h"
#include "data/sequence.h"
#include "support/errors.h"
#include "support/grab_fixture.h"

namespace hoidini::test {
namespace {

namespace fs = std::filesystem;

// The drink case under s1, s9 and s10, the lift case under s1, and the SMPL-X files under their
// usual names in one folder.
struct ImportInputs {
  GrabCase drink;
  std::string grab, smplx;
};

ImportInputs inputs(const std::string& name) {
  ImportInputs in{make_grab_case(name, "mug", "drink"), "", ""};
  const GrabCase lift = make_grab_case(name + "_lift", "mug", "lift");
  in.grab = in.drink.dir + "/import";
  in.smplx = in.drink.dir + "/smplx_files";
  fs::remove_all(in.grab);
  for (const char* s : {"s1", "s9", "s10"}) {
    fs::create_directories(in.grab + "/" + s);
    fs::copy_file(in.drink.flat(), in.grab + "/" + s + "/mug_drink_1.npz");
  }
  fs::copy_file(lift.flat(), in.grab + "/s1/mug_lift_1.npz");
  fs::create_directories(in.smplx);
  const body::SmplxPaths p = in.drink.smplx();
  const std::pair<std::string, std::string> files[] = {{p.model, "SMPLX_NEUTRAL.npz"},
                                                       {p.hand_ids, "mano_smplx_vertex_ids.json"},
                                                       {p.segmentation, "smplx_vert_segmentation.json"},
                                                       {p.anchors, "mano_contact_anchors_data.json"}};
  for (const auto& [from, to] : files)
    fs::copy_file(from, in.smplx + "/" + to, fs::copy_options::overwrite_existing);
  return in;
}

CommandResult cli(const std::string& args) {
  return run_command(std::string(HOIDINI_CLI) + " grab-import " + args);
}

bool one_line(const std::string& s) {
  return !s.empty() && s.back() == '\n' && std::count(s.begin(), s.end(), '\n') == 1;
}

TEST(GrabImport, SplitsBySubjectAndStoresTheReadSequences) {
  const ImportInputs in = inputs("import");
  const std::string out = in.drink.dir + "/dataset";
  fs::remove_all(out);
  const CommandResult r = cli("--grab " + in.grab + " --smplx " + in.smplx + " --meshes " +
                              in.drink.mesh_dir() + " --out " + out);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(contains(r.out, "imported 3 sequences")) << r.out;
  EXPECT_TRUE(contains(r.out, "1 skipped")) << r.out;

  const data::Dataset ds = data::Dataset::open(out);
  ASSERT_EQ(ds.entries().size(), 3u);
  EXPECT_EQ(ds.split("train").at(0).id, "s1/mug_drink_1");
  EXPECT_EQ(ds.split("val").at(0).id, "s9/mug_drink_1");
  EXPECT_EQ(ds.split("test").at(0).id, "s10/mug_drink_1");

  // Stored as the reader reads it (its values are checked against the twin in test_grab_reader).
  const data::Sequence stored = ds.load(ds.split("test").at(0));
  const data::GrabBody body = data::load_grab_body(data::grab_smplx_paths(in.smplx));
  data::GrabMeshes meshes(in.drink.mesh_dir(), 4000);
  const data::Sequence read = data::read_grab_sequence(in.drink.flat(), "s10/mug_drink_1", body, meshes, {});
  EXPECT_EQ(stored.prompt, "The person is drinking from a mug.");
  EXPECT_EQ(stored.frames(), read.frames());
  EXPECT_EQ(stored.joints, read.joints);
  EXPECT_EQ(stored.contacts, read.contacts);
  EXPECT_EQ(stored.local_points, read.local_points);
  EXPECT_EQ(stored.table, read.table);

  // A subject subset, lift kept, no validation subject.
  fs::remove_all(out);
  const CommandResult sub =
      cli("--grab " + in.grab + " --smplx " + in.smplx + "/SMPLX_NEUTRAL.npz --meshes " +
          in.drink.mesh_dir() + " --out " + out + " --subjects s1,s9 --val-subjects '' --skip-intents ''");
  ASSERT_EQ(sub.code, 0) << sub.out;
  const data::Dataset ds2 = data::Dataset::open(out);
  EXPECT_EQ(ds2.split("train").size(), 3u);
  EXPECT_EQ(ds2.entries().size(), 3u);
}

TEST(GrabImport, MissingInputsFailWithOneLine) {
  const ImportInputs in = inputs("import_missing");
  const std::string out = in.drink.dir + "/dataset_missing";
  const std::string meshes = " --meshes " + in.drink.mesh_dir();
  const struct {
    std::string args, part;
  } cases[] = {
      {"--grab " + in.grab + meshes + " --out " + out + " --smplx " + in.drink.dir + "/nowhere",
       "nowhere: no such file"},
      {"--grab " + in.drink.dir + "/nothing" + meshes + " --out " + out + " --smplx " + in.smplx,
       "nothing: no such folder"},
      {"--grab " + in.grab + " --out " + out + " --smplx " + in.smplx, "contact_meshes/mug.ply"},
      {"--grab " + in.grab + meshes + " --out " + out + " --smplx " + in.drink.dir + "/smplx/model.npz",
       "mano_smplx_vertex_ids.json: no such file"},
  };
  for (const auto& c : cases) {
    const CommandResult r = cli(c.args);
    EXPECT_EQ(r.code, 1) << r.out;
    EXPECT_TRUE(one_line(r.out) && contains(r.out, c.part)) << c.args << "\n" << r.out;
  }
  const CommandResult usage = cli("--grab " + in.grab);
  EXPECT_EQ(usage.code, 2);
  EXPECT_TRUE(one_line(usage.out) && contains(usage.out, "are required")) << usage.out;
  EXPECT_FALSE(fs::exists(out + "/index.json"));
}

}  // namespace
}  // namespace hoidini::test
