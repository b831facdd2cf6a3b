// models::writeFileAtomically (models/atomic_file.hpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <stdexcept>

#include <linework/models/atomic_file.hpp>

#include "support/files.hpp"

namespace fs = std::filesystem;
using linework::models::writeFileAtomically;
using linework::testing::readText;
using linework::testing::testTempDir;

TEST(AtomicFile, WritesAndReplacesWholeFiles) {
  const fs::path dir = testTempDir();
  const std::string path = (dir / "f.bin").string();
  const std::string bytes("a\0b\nc", 5);  // binary: the NUL and the newline are kept
  writeFileAtomically(path, bytes);
  EXPECT_EQ(readText(path), bytes);
  writeFileAtomically(path, "new");
  EXPECT_EQ(readText(path), "new");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}

TEST(AtomicFile, FailureSaysWhereAndLeavesTheOldFile) {
  const fs::path dir = testTempDir();
  const std::string missing = (dir / "none" / "f.txt").string();
  try {
    writeFileAtomically(missing, "x");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "cannot write '" + missing + "'");
  }
  // A folder in the way of the rename: the error says why, the temporary file is gone.
  fs::create_directories(dir / "taken" / "inside");
  const std::string taken = (dir / "taken").string();
  try {
    writeFileAtomically(taken, "x");
    FAIL() << "no throw";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("cannot write '" + taken + "': ", 0), 0u) << e.what();
  }
  EXPECT_TRUE(fs::is_directory(dir / "taken" / "inside"));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
}
