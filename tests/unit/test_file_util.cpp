// hs::AtomicFile and the file helpers of host/util/file_util.h: a file appears whole under its
// final name or not at all (uncommitted writes, failed writes, concurrent writers), and read and
// directory errors name the path.
#include "host/util/error.h"
#include "host/util/file_util.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <sys/resource.h>
#include <sys/stat.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace {

using hs_test::errorOf;
using hs_test::readBytes;
using hs_test::TempDir;
using hs_test::writeBytes;

namespace fs = std::filesystem;

bool hasTemporary(const TempDir& dir) {
  for (const auto& name : dir.entries())
    if (name.find(".tmp.") != std::string::npos) return true;
  return false;
}

TEST(AtomicFile, CommitWritesFile) {
  TempDir dir;
  std::string path = dir.file("out.bin");
  {
    hs::AtomicFile file(path);
    file.write("hello ");
    file.write(std::string("world\0!", 7));
    EXPECT_FALSE(fs::exists(path)); // not visible before commit
    file.commit();
  }
  EXPECT_EQ(readBytes(path), std::string("hello world\0!", 13));
  EXPECT_FALSE(hasTemporary(dir));
  hs::writeFileAtomic(path, "replaced");
  EXPECT_EQ(hs::readFile(path), "replaced");
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"out.bin"});
}

TEST(AtomicFile, UncommittedLeavesExistingFileIdentical) {
  TempDir dir;
  std::string path = dir.file("keep.ply");
  std::string original("original contents\n\x00\xff", 20);
  writeBytes(path, original);
  {
    hs::AtomicFile file(path);
    file.write(std::string(100000, 'x'));
    EXPECT_TRUE(hasTemporary(dir));
  }
  EXPECT_EQ(readBytes(path), original);
  EXPECT_FALSE(hasTemporary(dir));
  try {
    hs::AtomicFile file(path);
    file.write("partial");
    throw std::runtime_error("simulated failure mid-write");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(readBytes(path), original);
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"keep.ply"});
}

TEST(AtomicFile, UnwritableDirectory) {
  TempDir dir;
  // A path below a regular file fails with ENOTDIR, for root too.
  std::string regular = dir.file("plain");
  writeBytes(regular, "x");
  std::string path = regular + "/x.ply";
  std::string msg = errorOf([&] { hs::writeFileAtomic(path, "data"); });
  EXPECT_NE(msg.find(path + ": write failed: "), std::string::npos) << msg;
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"plain"});

  if (geteuid() != 0) { // chmod does not stop root
    std::string locked = dir.file("locked");
    ASSERT_EQ(mkdir(locked.c_str(), 0500), 0);
    std::string locked_path = locked + "/x.ply";
    msg = errorOf([&] { hs::writeFileAtomic(locked_path, "data"); });
    EXPECT_NE(msg.find(locked_path + ": write failed: "), std::string::npos) << msg;
    EXPECT_TRUE(fs::is_empty(locked));
    chmod(locked.c_str(), 0700);
  }
}

// Lowers RLIMIT_FSIZE so writes fail with EFBIG, the way a full disk fails with ENOSPC.
class FileSizeLimit {
public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &saved_);
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit lower = saved_;
    lower.rlim_cur = bytes;
    ok_ = setrlimit(RLIMIT_FSIZE, &lower) == 0;
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, old_handler_);
  }
  bool ok() const { return ok_; }

private:
  rlimit saved_{};
  void (*old_handler_)(int) = nullptr;
  bool ok_ = false;
};

TEST(AtomicFile, FailedWriteThrowsAndKeepsOldFile) {
  TempDir dir;
  std::string path = dir.file("big.ply");
  writeBytes(path, "old");
  std::string msg;
  {
    FileSizeLimit limit(4096);
    ASSERT_TRUE(limit.ok());
    msg = errorOf([&] {
      hs::AtomicFile file(path);
      for (int i = 0; i < 64; ++i) file.write(std::string(1024, 'y'));
      file.commit();
    });
  }
  EXPECT_NE(msg.find(path + ": write failed: " + std::strerror(EFBIG)), std::string::npos) << msg;
  EXPECT_EQ(readBytes(path), "old");
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"big.ply"});

  // Small enough to sit in the stdio buffer: the failure shows up only at flush/close.
  {
    FileSizeLimit limit(10);
    ASSERT_TRUE(limit.ok());
    msg = errorOf([&] { hs::writeFileAtomic(path, std::string(100, 'z')); });
  }
  EXPECT_NE(msg.find(path + ": write failed: "), std::string::npos) << msg;
  EXPECT_EQ(readBytes(path), "old");
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"big.ply"});
}

TEST(AtomicFile, ConcurrentWritersDoNotClash) {
  TempDir dir;
  std::string path = dir.file("shared.txt");
  std::vector<std::thread> threads;
  std::vector<std::string> contents;
  for (int t = 0; t < 8; ++t) contents.push_back(std::string(50000 + t, char('a' + t)));
  for (int t = 0; t < 8; ++t)
    threads.emplace_back([&, t] {
      for (int k = 0; k < 20; ++k) hs::writeFileAtomic(path, contents[t]);
    });
  for (auto& th : threads) th.join();
  std::string result = hs::readFile(path);
  bool whole = false;
  for (const auto& c : contents) whole = whole || result == c;
  EXPECT_TRUE(whole) << "torn file of " << result.size() << " bytes";
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"shared.txt"});
}

TEST(AtomicFile, ReadFileErrors) {
  TempDir dir;
  std::string msg = errorOf([&] { hs::readFile(dir.file("nope")); });
  EXPECT_NE(msg.find(dir.file("nope") + ": cannot read: " + std::strerror(ENOENT)),
            std::string::npos)
      << msg;
  msg = errorOf([&] { hs::readFile(dir.path()); });
  EXPECT_NE(msg.find(dir.path() + ": cannot read: "), std::string::npos) << msg;
}

TEST(AtomicFile, MakeDirectories) {
  TempDir dir;
  std::string nested = dir.file("a/b//c/");
  hs::makeDirectories(nested);
  EXPECT_TRUE(fs::is_directory(dir.file("a/b/c")));
  hs::makeDirectories(nested); // exists already: fine
  hs::writeFileAtomic(dir.file("a/b/c/f.txt"), "ok");
  EXPECT_EQ(hs::readFile(dir.file("a/b/c/f.txt")), "ok");

  std::string regular = dir.file("a/file");
  writeBytes(regular, "x");
  std::string msg = errorOf([&] { hs::makeDirectories(regular + "/sub"); });
  EXPECT_NE(msg.find(regular + "/sub: cannot create directory"), std::string::npos) << msg;
  msg = errorOf([&] { hs::makeDirectories(regular); });
  EXPECT_NE(msg.find(regular + ": cannot create directory: " + std::strerror(ENOTDIR)),
            std::string::npos)
      << msg;

  if (geteuid() != 0) {
    std::string locked = dir.file("locked");
    ASSERT_EQ(mkdir(locked.c_str(), 0500), 0);
    msg = errorOf([&] { hs::makeDirectories(locked); });
    EXPECT_NE(msg.find(locked + ": directory is not writable"), std::string::npos) << msg;
    chmod(locked.c_str(), 0700);
  }
}

} // namespace
