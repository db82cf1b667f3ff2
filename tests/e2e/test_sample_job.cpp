// The `sample` job's outputs (host/job/sample.h): a signal stops it with no output and no
// temporary, the files that were there before as they were (a second signal too: the handler
// removes the temporaries, host/job/interrupt.h); the pose file and its record `<out>.json` are
// written both or neither (host/util/file_util.h commitTogether); the record names the gesture
// file by its content, never by its path.
#include "host/job/interrupt.h"
#include "host/util/error.h"
#include "host/util/file_util.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/types.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;

namespace {

using hs_test::TempDir;

// FNV-1a 64 of the bytes, as 16 hex digits (written out here, independent of host/util/hash.h).
std::string fnv1a64Hex(const std::string& bytes) {
  uint64_t h = 14695981039346656037ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
  return text;
}

// Whether `path` holds exactly `bytes`. Reads at most one byte more: a large file that replaced
// it is neither read whole nor printed.
bool holds(const std::string& path, const std::string& bytes) {
  std::ifstream in(path, std::ios::binary);
  std::string got(bytes.size() + 1, '\0');
  in.read(&got[0], std::streamsize(got.size()));
  got.resize(size_t(in.gcount()));
  return got == bytes;
}

// Names in `dir` that hold ".tmp." (AtomicFile's <name>.tmp.<pid>.<n>).
std::vector<std::string> temporaries(const TempDir& dir) {
  std::vector<std::string> out;
  for (const std::string& name : dir.entries())
    if (name.find(".tmp.") != std::string::npos) out.push_back(name);
  return out;
}

// Waits until a temporary of `name` in `dir` holds more than `bytes` (the run is writing):
// false when the child ended first or the deadline passed.
bool waitForTemporary(pid_t pid, const TempDir& dir, const std::string& name, uintmax_t bytes) {
  const auto deadline = std::chrono::steady_clock::now() + hs_test::waitLimit(30);
  while (std::chrono::steady_clock::now() < deadline) {
    int raw = 0;
    if (::waitpid(pid, &raw, WNOHANG) == pid) return false;
    for (const std::string& t : temporaries(dir)) {
      std::error_code ec;
      const uintmax_t size = fs::file_size(dir / t, ec);
      if (t.rfind(name + ".tmp.", 0) == 0 && !ec && size > bytes) return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return false;
}

// Waits for the child; one still running at the deadline (it ignored the signal) is killed
// with SIGKILL, so the test fails instead of hanging.
hs_test::Exit waitOrKill(pid_t pid) {
  const auto deadline = std::chrono::steady_clock::now() + hs_test::waitLimit(60);
  while (std::chrono::steady_clock::now() < deadline) {
    int raw = 0;
    if (::waitpid(pid, &raw, WNOHANG) == pid) {
      hs_test::Exit e;
      if (WIFEXITED(raw)) e.exited = true, e.status = WEXITSTATUS(raw);
      if (WIFSIGNALED(raw)) e.signal = WTERMSIG(raw);
      return e;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ::kill(pid, SIGKILL);
  ADD_FAILURE() << "still running at the deadline: killed";
  return hs_test::waitFor(pid);
}

// A run long enough to be signalled mid-write (5e6 uniform samples are 520 MB of .npy; no
// penetration check, so the first megabytes come within milliseconds).
std::vector<std::string> longRun(const std::string& out, const char* count = "5000000") {
  return {HANDSYNTH_CLI, "sample",    "--mode", "uniform", "--count", count, "--max-penetration",
          "0",           "--threads", "2",      "--quiet", "--out",   out};
}

const char kOldPoses[] = "old poses, not to be lost\n";
const char kOldRecord[] = "{\"old\": \"record\"}\n";

TEST(SampleJob, ASignalStopsItWithNothingWrittenAndTheOldFilesKept) {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    SCOPED_TRACE(hs::signalName(sig));
    TempDir dir, logs;
    const std::string out = dir / "poses.npy";
    hs_test::writeBytes(out, kOldPoses);
    hs_test::writeBytes(out + ".json", kOldRecord);
    const pid_t pid = hs_test::spawn(longRun(out), logs / "log.txt");
    ASSERT_TRUE(waitForTemporary(pid, dir, "poses.npy", 1 << 20))
        << hs_test::readBytes(logs / "log.txt");
    ::kill(pid, sig);
    const hs_test::Exit e = waitOrKill(pid);
    const std::string log = hs_test::readBytes(logs / "log.txt");
    ASSERT_TRUE(e.exited) << "killed by signal " << e.signal << ": " << log;
    EXPECT_EQ(e.status, 128 + sig) << log;
    EXPECT_NE(log.find("stopped by " + hs::signalName(sig)), std::string::npos) << log;
    EXPECT_NE(log.find("nothing written"), std::string::npos) << log;
    EXPECT_EQ(dir.entries(), (std::vector<std::string>{"poses.npy", "poses.npy.json"}));
    EXPECT_TRUE(holds(out, kOldPoses));
    EXPECT_TRUE(holds(out + ".json", kOldRecord));
  }
}

TEST(SampleJob, TwoSignalsInARowLeaveNoTemporary) {
  // However the two land (the second ending the process at once, or both seen as one), no
  // temporary stays and the old files are as they were.
  for (int sig : {SIGINT, SIGTERM}) {
    SCOPED_TRACE(hs::signalName(sig));
    TempDir dir, logs;
    const std::string out = dir / "poses.npy";
    hs_test::writeBytes(out, kOldPoses);
    const pid_t pid = hs_test::spawn(longRun(out), logs / "log.txt");
    ASSERT_TRUE(waitForTemporary(pid, dir, "poses.npy", 1 << 20));
    ::kill(pid, sig);
    ::kill(pid, sig);
    const hs_test::Exit e = waitOrKill(pid);
    const std::string log = hs_test::readBytes(logs / "log.txt");
    EXPECT_TRUE((e.exited && e.status == 128 + sig) || e.signal == sig)
        << "exited " << e.exited << " status " << e.status << " signal " << e.signal << ": " << log;
    EXPECT_EQ(temporaries(dir), std::vector<std::string>());
    EXPECT_EQ(dir.entries(), (std::vector<std::string>{"poses.npy"}));
    EXPECT_TRUE(holds(out, kOldPoses));
  }
}

TEST(SampleJob, ASecondSignalRemovesTheTemporariesAsItEndsTheProcess) {
  // Deterministic: a child process gets the signal twice by raise(), which runs the handler
  // before it returns. Everything that allocates happens before the fork.
  TempDir dir;
  const std::string path = dir / "poses.csv";
  hs_test::writeBytes(path, kOldPoses);
  hs::AtomicFile file(path);
  file.write(std::string(1 << 16, 'x'));
  file.finish(); // on disk, under the temporary's name
  const std::string temp = file.tempPath();
  ASSERT_TRUE(fs::exists(temp));
  const hs::UnlinkOnSecondSignal guard(temp);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    hs::installInterruptHandlers();
    ::raise(SIGTERM);
    if (hs::interruptSignal() != SIGTERM || ::access(temp.c_str(), F_OK) != 0) ::_exit(3);
    ::raise(SIGTERM); // the second: the process ends here
    ::_exit(4);
  }
  const hs_test::Exit e = hs_test::waitFor(pid);
  EXPECT_FALSE(e.exited) << "exit status " << e.status << " (3: the first signal did not just "
                         << "ask to stop; 4: the second did not end the process)";
  EXPECT_EQ(e.signal, SIGTERM);
  EXPECT_FALSE(fs::exists(temp));
  EXPECT_TRUE(holds(path, kOldPoses));
}

TEST(SampleJob, TheRecordNamesTheGestureFileByItsContentNotItsPath) {
  TempDir dir;
  const std::string gestures = hs_test::readBytes(hs_test::dataFile("gestures.csv"));
  fs::create_directories(dir / "a");
  fs::create_directories(dir / "b/c");
  hs_test::writeBytes(dir / "a/gestures.csv", gestures);
  hs_test::writeBytes(dir / "b/c/copy.csv", gestures);
  auto sample = [&](const std::string& file, const std::string& out) {
    const hs_test::CliRun r =
        hs_test::runCli("sample --mode gestures --count 16 --seed 3 --max-penetration 0 --quiet" +
                        (file.empty() ? std::string() : " --gestures " + file) + " --out " + out);
    EXPECT_EQ(r.status, 0) << r.output;
    return hs_test::readBytes(out + ".json");
  };
  const std::string a = sample(dir / "a/gestures.csv", dir / "a.csv");
  const std::string b = sample(dir / "b/c/copy.csv", dir / "b.csv");
  const std::string bundled = sample("", dir / "d.csv");
  EXPECT_EQ(a, b); // one file's content in two places: one record
  EXPECT_EQ(a, bundled);
  EXPECT_EQ(a.find(dir.path()), std::string::npos) << a;
  EXPECT_EQ(a.find("gestures.csv"), std::string::npos) << a;
  const nlohmann::json record = nlohmann::json::parse(a);
  EXPECT_EQ(record["sampler"]["gestures_fnv1a64"], fnv1a64Hex(gestures)) << a;
  EXPECT_EQ(hs_test::readBytes(dir / "a.csv"), hs_test::readBytes(dir / "b.csv"));
}

TEST(SampleJob, ARecordThatCannotBeWrittenLeavesNoPoseFile) {
  // <out>.json a directory from the start: refused before any sample, naming it.
  {
    TempDir dir;
    const std::string out = dir / "poses.csv";
    hs_test::writeBytes(out, kOldPoses);
    fs::create_directories(out + ".json");
    const hs_test::CliRun r =
        hs_test::runCli("sample --count 8 --max-penetration 0 --quiet --out " + out);
    EXPECT_EQ(r.status, 1) << r.output;
    EXPECT_NE(r.output.find(out + ".json: exists and is not a regular file"), std::string::npos)
        << r.output;
    EXPECT_TRUE(holds(out, kOldPoses));
    EXPECT_EQ(dir.entries(), (std::vector<std::string>{"poses.csv", "poses.csv.json"}));
  }
  // ... or made while the run is writing (so only the rename can fail): still no pose file.
  for (const bool old_poses : {false, true}) {
    SCOPED_TRACE(old_poses ? "an old pose file" : "no old pose file");
    TempDir dir, logs;
    const std::string out = dir / "poses.npy";
    if (old_poses) hs_test::writeBytes(out, kOldPoses);
    const pid_t pid = hs_test::spawn(longRun(out, "1000000"), logs / "log.txt");
    ASSERT_TRUE(waitForTemporary(pid, dir, "poses.npy", 1 << 20));
    fs::create_directories(out + ".json");
    const bool still_running = !temporaries(dir).empty();
    const hs_test::Exit e = waitOrKill(pid);
    const std::string log = hs_test::readBytes(logs / "log.txt");
    ASSERT_TRUE(still_running) << "the run ended before the directory was made: nothing tested";
    EXPECT_TRUE(e.exited);
    EXPECT_EQ(e.status, 1) << log;
    EXPECT_NE(log.find(out + ".json: write failed: Is a directory"), std::string::npos) << log;
    EXPECT_EQ(temporaries(dir), std::vector<std::string>());
    if (old_poses)
      EXPECT_TRUE(holds(out, kOldPoses));
    else
      EXPECT_FALSE(fs::exists(out));
  }
}

TEST(SampleJob, APoseFileThatCannotBeRenamedUndoesTheRecord) {
  // The record goes in first; when the pose file's rename then fails (its name became a
  // directory while the run was writing), the old record is put back.
  TempDir dir, logs;
  const std::string out = dir / "poses.npy";
  hs_test::writeBytes(out + ".json", kOldRecord);
  const pid_t pid = hs_test::spawn(longRun(out, "1000000"), logs / "log.txt");
  ASSERT_TRUE(waitForTemporary(pid, dir, "poses.npy", 1 << 20));
  fs::create_directories(out);
  const bool still_running = !temporaries(dir).empty();
  const hs_test::Exit e = waitOrKill(pid);
  const std::string log = hs_test::readBytes(logs / "log.txt");
  ASSERT_TRUE(still_running) << "the run ended before the directory was made: nothing tested";
  EXPECT_EQ(e.status, 1) << log;
  EXPECT_NE(
      log.find(out + ": write failed: Is a directory; " + out + ".json left as it was before"),
      std::string::npos)
      << log;
  EXPECT_TRUE(holds(out + ".json", kOldRecord));
  EXPECT_EQ(temporaries(dir), std::vector<std::string>());
  EXPECT_TRUE(fs::is_directory(out));
}

TEST(SampleJob, CommitTogetherWritesBothOrNeither) {
  // Two AtomicFiles in `dir` with new contents, `block` made a directory after they were
  // opened, then commitTogether: its error message ("" when it succeeds). The files are
  // destroyed before it returns (their temporaries removed).
  auto commit = [](const TempDir& dir, const std::string& block) {
    hs::AtomicFile a(dir / "a"), b(dir / "b");
    a.write("new a\n");
    b.write("new b\n");
    if (!block.empty()) fs::create_directories(dir / block);
    try {
      hs::commitTogether(a, b);
    } catch (const hs::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  { // Both replaced; nothing else left (the old a's hard link removed).
    TempDir dir;
    hs_test::writeBytes(dir / "a", "old a\n");
    hs_test::writeBytes(dir / "b", "old b\n");
    EXPECT_EQ(commit(dir, ""), "");
    EXPECT_EQ(hs_test::readBytes(dir / "a"), "new a\n");
    EXPECT_EQ(hs_test::readBytes(dir / "b"), "new b\n");
    EXPECT_EQ(dir.entries(), (std::vector<std::string>{"a", "b"}));
  }
  for (const bool old_a : {true, false}) { // b cannot be renamed: a undone
    SCOPED_TRACE(old_a ? "an old a" : "no old a");
    TempDir dir;
    if (old_a) hs_test::writeBytes(dir / "a", "old a\n");
    const std::string message = commit(dir, "b");
    EXPECT_NE(message.find(dir / "b" + ": write failed: Is a directory; " + dir / "a" +
                           " left as it was before"),
              std::string::npos)
        << message;
    if (old_a)
      EXPECT_EQ(hs_test::readBytes(dir / "a"), "old a\n");
    else
      EXPECT_FALSE(fs::exists(dir / "a"));
    const std::vector<std::string> left =
        old_a ? std::vector<std::string>{"a", "b"} : std::vector<std::string>{"b"};
    EXPECT_EQ(dir.entries(), left);
  }
  { // a cannot be renamed: nothing renamed
    TempDir dir;
    hs_test::writeBytes(dir / "b", "old b\n");
    const std::string message = commit(dir, "a");
    EXPECT_NE(message.find(dir / "a" + ": write failed: Is a directory"), std::string::npos)
        << message;
    EXPECT_EQ(hs_test::readBytes(dir / "b"), "old b\n");
    EXPECT_EQ(dir.entries(), (std::vector<std::string>{"a", "b"}));
    EXPECT_TRUE(fs::is_directory(dir / "a"));
  }
}

} // namespace
