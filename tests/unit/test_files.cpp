// The project's two file primitives: io::read_file (whole files, bytes as on disk) and
// nn::write_file_atomically (never a half-written file under the final name).
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>
#include <string>

#include <unistd.h>

#include "io/read_file.h"
#include "nn/atomic_file.h"

namespace {

namespace fs = std::filesystem;
using namespace hoidini;

std::string scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("hoidini_test_files_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return (dir / name).string();
}

void write_bytes(const std::string& path, const std::string& bytes) {
  nn::write_file_atomically(path, [&](std::ostream& o) { o.write(bytes.data(), std::streamsize(bytes.size())); });
}

TEST(Files, ReadGivesBackTheBytesWrittenIncludingNulsAndCarriageReturns) {
  const std::string path = scratch("bytes.bin");
  std::string bytes("a\0b\r\nc\xff", 7);
  bytes += std::string(1 << 20, 'x');  // past any stream buffer
  write_bytes(path, bytes);
  EXPECT_EQ(io::read_file(path), bytes);
  EXPECT_FALSE(fs::exists(path + ".partial"));
}

TEST(Files, AnEmptyFileIsEmptyNotMissing) {
  const std::string path = scratch("empty");
  write_bytes(path, "");
  const auto got = io::read_file(path);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(*got, "");
}

TEST(Files, AbsentFilesAndFoldersCannotBeOpened) {
  EXPECT_FALSE(io::read_file(scratch("absent")).has_value());
  EXPECT_FALSE(io::read_file(fs::path(scratch("x")).parent_path().string()).has_value()) << "a folder";
  try {
    io::read_file_or_fail(scratch("absent"), "job record");
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_EQ(std::string(e.what()), scratch("absent") + ": cannot open the job record");
  }
}

TEST(Files, AWriterThatThrowsLeavesNeitherTheFileNorItsPartial) {
  const std::string path = scratch("thrown");
  write_bytes(path, "old");
  EXPECT_THROW(nn::write_file_atomically(path, [](std::ostream& o) {
                 o << "half";
                 throw std::runtime_error("stop");
               }),
               std::runtime_error);
  EXPECT_EQ(io::read_file(path), "old") << "the previous content stays";
  EXPECT_FALSE(fs::exists(path + ".partial"));
}

TEST(Files, AnUnwritableFolderIsNamedInTheError) {
  try {
    write_bytes("/proc/hoidini-no-such/x", "y");
    FAIL() << "no error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("/proc/hoidini-no-such/x: cannot open for writing"), std::string::npos) << e.what();
  }
}

}  // namespace
