#include "sortlast/io/atomic_file.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "io_test_support.hpp"

namespace sortlast {
namespace {

using test::bytes_of;
using test::read_bytes;
using test::TestDir;

TEST(AtomicFile, WritesTheWholeFileAndLeavesNoTemporary) {
  TestDir dir;
  write_file_atomically(dir / "out.bin", bytes_of("hello"));
  EXPECT_EQ(read_bytes(dir / "out.bin"), bytes_of("hello"));
  EXPECT_EQ(dir.entries(), std::set<std::string>{"out.bin"});
}

TEST(AtomicFile, ReplacesAnExistingFile) {
  TestDir dir;
  write_file_atomically(dir / "out.bin", bytes_of("old contents"));
  write_file_atomically(dir / "out.bin", bytes_of("new"));
  EXPECT_EQ(read_bytes(dir / "out.bin"), bytes_of("new"));
  EXPECT_EQ(dir.entries(), std::set<std::string>{"out.bin"});
}

TEST(AtomicFile, WritesAnEmptyFile) {
  TestDir dir;
  write_file_atomically(dir / "empty", {});
  EXPECT_TRUE(std::filesystem::exists(dir / "empty"));
  EXPECT_EQ(std::filesystem::file_size(dir / "empty"), 0u);
}

TEST(AtomicFile, MissingDirectoryIsAnErrorNamingThePathAndLeavesNothing) {
  TestDir dir;
  const auto target = dir / "no_such_dir" / "out.bin";
  try {
    write_file_atomically(target, bytes_of("x"));
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(target.string()), std::string::npos) << message;
    EXPECT_NE(message.find("No such file or directory"), std::string::npos) << message;
  }
  EXPECT_TRUE(dir.entries().empty());
}

TEST(AtomicFile, TemporaryIsHiddenInTheTargetDirectoryUntilCommit) {
  TestDir dir;
  AtomicFile file(dir / "out.bin");
  EXPECT_EQ(file.temporary().parent_path(), dir.path());
  EXPECT_EQ(file.temporary().filename().string().rfind(".out.bin.tmp.", 0), 0u);
  file.write(bytes_of("abc"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.bin"));
  file.commit();
  EXPECT_EQ(read_bytes(dir / "out.bin"), bytes_of("abc"));
  EXPECT_EQ(dir.entries(), std::set<std::string>{"out.bin"});
}

TEST(AtomicFile, AbandonedWriteLeavesNoFileAndKeepsTheOldOne) {
  TestDir dir;
  { AtomicFile file(dir / "fresh.bin"); file.write(bytes_of("partial")); }
  EXPECT_TRUE(dir.entries().empty());

  write_file_atomically(dir / "kept.bin", bytes_of("old"));
  try {
    AtomicFile file(dir / "kept.bin");
    file.write(bytes_of("half of the new conte"));
    throw std::runtime_error("the writer failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(read_bytes(dir / "kept.bin"), bytes_of("old"));
  EXPECT_EQ(dir.entries(), std::set<std::string>{"kept.bin"});
}

TEST(AtomicFile, FailedRenameRemovesTheTemporary) {
  TestDir dir;
  std::filesystem::create_directories(dir / "occupied" / "inside");
  AtomicFile file(dir / "occupied");
  file.write(bytes_of("data"));
  try {
    file.commit();
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "occupied").string()), std::string::npos) << e.what();
  }
  EXPECT_EQ(dir.entries(), std::set<std::string>{"occupied"});
  EXPECT_TRUE(std::filesystem::is_directory(dir / "occupied" / "inside"));
}

TEST(AtomicFile, TwoOpenAtOnceUseDifferentTemporaries) {
  TestDir dir;
  AtomicFile a(dir / "same.bin"), b(dir / "same.bin");
  EXPECT_NE(a.temporary(), b.temporary());
  a.write(bytes_of("a"));
  b.write(bytes_of("b"));
  a.commit();
  b.commit();
  EXPECT_EQ(read_bytes(dir / "same.bin"), bytes_of("b"));
  EXPECT_EQ(dir.entries(), std::set<std::string>{"same.bin"});
}

}  // namespace
}  // namespace sortlast
