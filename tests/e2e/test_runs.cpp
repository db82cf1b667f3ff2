// Runs that survive: one writer per output directory, interruption by a signal (or
// SIGKILL) then --resume ending byte for byte as an uninterrupted run, refusal of another run's
// directory and --overwrite leaving nothing stale, shards merged into exactly the single run,
// and merge refusing missing or duplicated shards. Every comparison is of whole output trees:
// each file's bytes (the lock files are empty after a run).
#include "host/job/run_dir.h"
#include "host/job/run_spec.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;

namespace {

using hs_test::TempDir;
using hs_test::tree;
using hs_test::treeDifference;

using hs_test::manifestLines;

// The run every test repeats: 120 poses, meshes as batched npy, EXR maps of two cameras, PNG
// previews (the contact sheet), small chunks so a signal lands mid-run.
std::vector<std::string> runArgs(const std::string& poses, const std::string& out) {
  return {HANDSYNTH_CLI, "generate", "--poses",  poses,       "--out",  out,
          "--mesh",      "npy",      "--camera", "back,palm", "--size", "96x96",
          "--preview",   "--chunk",  "8",        "--backend", "tbb",    "--quiet"};
}

std::string argsText(const std::vector<std::string>& argv) {
  std::string s;
  for (size_t i = 1; i < argv.size(); ++i) s += (i > 1 ? " " : "") + argv[i];
  return s;
}

// The first n poses of data/poses.csv as a pose file in `dir`.
std::string posesHead(const TempDir& dir, size_t n) {
  const std::string path = dir / ("p" + std::to_string(n) + ".csv");
  std::ifstream in(hs_test::dataFile("poses.csv"));
  std::ofstream out(path);
  std::string line;
  for (size_t i = 0; i <= n && std::getline(in, line); ++i) out << line << '\n';
  return path;
}

std::string poses120(const TempDir& dir) {
  return posesHead(dir, 120);
}

// Starts the run, waits until its manifest lists at least `lines` poses, sends `sig`, and
// returns how it ended.
hs_test::Exit interruptAfter(const std::vector<std::string>& argv, const std::string& log,
                             const std::string& manifest, size_t lines, int sig) {
  const pid_t pid = hs_test::spawn(argv, log);
  const auto deadline = std::chrono::steady_clock::now() + hs_test::waitLimit(30);
  while (manifestLines(manifest) < lines && std::chrono::steady_clock::now() < deadline) {
    int raw = 0;
    if (::waitpid(pid, &raw, WNOHANG) == pid) {
      hs_test::Exit e;
      e.exited = WIFEXITED(raw);
      e.status = e.exited ? WEXITSTATUS(raw) : -1;
      return e; // ended before the signal
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ::kill(pid, sig);
  return hs_test::waitFor(pid);
}

TEST(Runs, InterruptedBySignalThenResumedIsByteIdenticalToOneRun) {
  TempDir dir;
  const std::string poses = poses120(dir);
  hs_test::CliRun whole = hs_test::runCli(argsText(runArgs(poses, dir / "whole")));
  ASSERT_EQ(whole.status, 0) << whole.output;
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    SCOPED_TRACE(sig);
    const std::string out = dir / ("run" + std::to_string(sig));
    const hs_test::Exit e =
        interruptAfter(runArgs(poses, out), dir / "log.txt", out + "/manifest.jsonl", 16, sig);
    const std::string log = hs_test::readBytes(dir / "log.txt");
    ASSERT_TRUE(e.exited) << "killed by signal " << e.signal << ": " << log;
    ASSERT_EQ(e.status, 128 + sig) << log; // stopped cleanly, 128 + signal
    const size_t listed = manifestLines(out + "/manifest.jsonl");
    EXPECT_GE(listed, 16u);
    EXPECT_LT(listed, 120u) << "the run finished before the signal; nothing was tested";
    EXPECT_EQ(listed % 8, 0u); // whole chunks: the ones in flight were finished, then listed
    EXPECT_FALSE(fs::exists(out + "/dataset.json")); // not complete
    for (const auto& [rel, bytes] : tree(out)) EXPECT_EQ(rel.find(".tmp."), std::string::npos);
    // The same command again without --resume refuses; with it, continues.
    hs_test::CliRun again = hs_test::runCli(argsText(runArgs(poses, out)));
    EXPECT_EQ(again.status, 1);
    EXPECT_NE(again.output.find("holds the outputs of another run"), std::string::npos)
        << again.output;
    std::vector<std::string> resume = runArgs(poses, out);
    resume.push_back("--resume");
    hs_test::CliRun r = hs_test::runCli(argsText(resume));
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(treeDifference(dir / "whole", out), "");
  }
}

TEST(Runs, KilledThenResumedIsByteIdenticalAndLeavesNoTemporaries) {
  TempDir dir;
  const std::string poses = poses120(dir);
  ASSERT_EQ(hs_test::runCli(argsText(runArgs(poses, dir / "whole"))).status, 0);
  const std::string out = dir / "killed";
  const hs_test::Exit e =
      interruptAfter(runArgs(poses, out), dir / "log.txt", out + "/manifest.jsonl", 8, SIGKILL);
  ASSERT_EQ(e.signal, SIGKILL) << hs_test::readBytes(dir / "log.txt");
  std::vector<std::string> resume = runArgs(poses, out);
  resume.push_back("--resume");
  hs_test::CliRun r = hs_test::runCli(argsText(resume));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(treeDifference(dir / "whole", out), "");
  // Resuming a finished run makes nothing new and changes nothing.
  hs_test::CliRun done = hs_test::runCli(argsText(resume));
  ASSERT_EQ(done.status, 0) << done.output;
  EXPECT_EQ(treeDifference(dir / "whole", out), "");
}

TEST(Runs, ASampledRunResumedKeepsItsSamplesAndTotals) {
  // The sampler's totals in dataset.json (samples, draws rejected for penetration) count the
  // earlier run's listed samples once, whether the run was cut short or already complete.
  TempDir dir;
  auto args = [&](const std::string& out) {
    return std::vector<std::string>{
        HANDSYNTH_CLI, "generate", "--sample",  "prior",  "--count", "160",    "--seed",
        "9",           "--shapes", "sample",    "--mesh", "ply",     "--maps", "none",
        "--chunk",     "8",        "--backend", "tbb",    "--quiet", "--out",  out};
  };
  ASSERT_EQ(hs_test::runCli(argsText(args(dir / "whole"))).status, 0);
  const std::string out = dir / "cut";
  const hs_test::Exit e =
      interruptAfter(args(out), dir / "log.txt", out + "/manifest.jsonl", 16, SIGTERM);
  ASSERT_TRUE(e.exited) << hs_test::readBytes(dir / "log.txt");
  std::vector<std::string> resume = args(out);
  resume.push_back("--resume");
  for (int round = 0; round < 2; ++round) { // cut short, then already complete
    hs_test::CliRun r = hs_test::runCli(argsText(resume));
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(treeDifference(dir / "whole", out), "") << "round " << round;
  }
}

TEST(Runs, ResumeRefusesAnotherCommandNamingTheDifference) {
  TempDir dir;
  const std::string poses = posesHead(dir, 16);
  ASSERT_EQ(hs_test::runCli(argsText(runArgs(poses, dir / "o"))).status, 0);
  std::vector<std::string> other = runArgs(poses, dir / "o");
  other.insert(other.end(), {"--tess", "6", "--resume"});
  hs_test::CliRun r = hs_test::runCli(argsText(other));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("tess: 8 -> 6"), std::string::npos) << r.output;
}

TEST(Runs, ASecondWriterIsRefusedWhileTheLockIsHeld) {
  TempDir dir;
  fs::create_directories(dir / "o");
  {
    hs::RunLock held(dir / "o", ".handsynth.lock");
    hs_test::CliRun r = hs_test::runCli("generate --poses " + hs_test::dataFile("gestures.csv") +
                                        " --quiet --out " + dir / "o");
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.output.find("another handsynth run holds"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("pid " + std::to_string(::getpid())), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "o/manifest.jsonl"));
  }
  // Released: the run goes through.
  EXPECT_EQ(hs_test::runCli("generate --poses " + hs_test::dataFile("gestures.csv") +
                            " --quiet --out " + dir / "o")
                .status,
            0);
}

TEST(Runs, OverwriteLeavesNoStaleFile) {
  TempDir dir;
  const std::string poses = poses120(dir);
  // A long run (killed mid-way, leaving files of unlisted poses too), then a shorter one
  // with --overwrite: the directory must be exactly a fresh short run.
  const std::string out = dir / "o";
  interruptAfter(runArgs(poses, out), dir / "log.txt", out + "/manifest.jsonl", 24, SIGKILL);
  std::vector<std::string> shorter = runArgs(posesHead(dir, 10), out);
  shorter.push_back("--overwrite");
  hs_test::CliRun r = hs_test::runCli(argsText(shorter));
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_EQ(hs_test::runCli(argsText(runArgs(posesHead(dir, 10), dir / "fresh"))).status, 0);
  EXPECT_EQ(treeDifference(dir / "fresh", out), "");
}

TEST(Runs, ShardsMergedAreTheSingleRunByteForByte) {
  TempDir dir;
  const std::string poses = poses120(dir);
  ASSERT_EQ(hs_test::runCli(argsText(runArgs(poses, dir / "whole"))).status, 0);
  for (int n : {1, 3, 7}) {
    SCOPED_TRACE(n);
    // Shards into one shared directory, and (n = 3) each into its own.
    const std::string shared = dir / ("shared" + std::to_string(n));
    std::vector<std::string> own;
    for (int i = 0; i < n; ++i) {
      std::vector<std::string> args = runArgs(poses, shared);
      args.insert(args.end(), {"--shard", std::to_string(i) + "/" + std::to_string(n)});
      hs_test::CliRun r = hs_test::runCli(argsText(args));
      ASSERT_EQ(r.status, 0) << r.output;
      if (n == 3) {
        own.push_back(dir / ("own" + std::to_string(i)));
        args = runArgs(poses, own.back());
        args.insert(args.end(), {"--shard", std::to_string(i) + "/3"});
        ASSERT_EQ(hs_test::runCli(argsText(args)).status, 0);
      }
    }
    if (n == 1) { // one shard is the run itself
      EXPECT_EQ(treeDifference(dir / "whole", shared), "");
      continue;
    }
    hs_test::CliRun status = hs_test::runCli("status " + shared);
    EXPECT_NE(status.output.find("all shards complete"), std::string::npos) << status.output;
    hs_test::CliRun m = hs_test::runCli("merge " + shared);
    ASSERT_EQ(m.status, 0) << m.output;
    EXPECT_EQ(treeDifference(dir / "whole", shared), "");
    if (n == 3) {
      hs_test::CliRun m2 = hs_test::runCli("merge --out " + dir / "merged" + " " + own[0] + " " +
                                           own[1] + " " + own[2]);
      ASSERT_EQ(m2.status, 0) << m2.output;
      EXPECT_EQ(treeDifference(dir / "whole", dir / "merged"), "");
    }
  }
}

TEST(Runs, SampledShardsMergedSumTheSamplerTotals) {
  // dataset.json's samples and draws rejected for penetration are the single run's after merge.
  TempDir dir;
  auto args = [&](const std::string& out) {
    return "generate --sample prior --count 40 --seed 3 --shapes sample --mesh ply --maps none "
           "--backend tbb --quiet --chunk 8 --out " +
           out;
  };
  ASSERT_EQ(hs_test::runCli(args(dir / "whole")).status, 0);
  for (int i = 0; i < 3; ++i)
    ASSERT_EQ(hs_test::runCli(args(dir / "sh") + " --shard " + std::to_string(i) + "/3").status, 0);
  ASSERT_EQ(hs_test::runCli("merge " + dir / "sh").status, 0);
  EXPECT_EQ(treeDifference(dir / "whole", dir / "sh"), "");
  EXPECT_NE(hs_test::readBytes(dir / "sh/dataset.json").find("\"samples\":40,"), std::string::npos);
}

TEST(Runs, MergeNamesAMissingDuplicatedOrIncompleteShard) {
  TempDir dir;
  const std::string poses = posesHead(dir, 30);
  auto shard = [&](const std::string& out, const std::string& spec,
                   std::vector<std::string> extra = {}) {
    std::vector<std::string> args = runArgs(poses, out);
    args.insert(args.end(), {"--shard", spec});
    args.insert(args.end(), extra.begin(), extra.end());
    return hs_test::runCli(argsText(args));
  };
  ASSERT_EQ(shard(dir / "a", "0/3").status, 0);
  ASSERT_EQ(shard(dir / "a", "2/3").status, 0);
  hs_test::CliRun missing = hs_test::runCli("merge " + dir / "a");
  EXPECT_EQ(missing.status, 1);
  EXPECT_NE(missing.output.find("shard 1 of 3 is missing"), std::string::npos) << missing.output;
  hs_test::CliRun st = hs_test::runCli("status " + dir / "a");
  EXPECT_NE(st.output.find("shard 1/3  not started"), std::string::npos) << st.output;
  ASSERT_EQ(shard(dir / "b", "2/3").status, 0);
  hs_test::CliRun twice = hs_test::runCli("merge " + dir / "a" + " " + dir / "b");
  EXPECT_EQ(twice.status, 1);
  EXPECT_NE(twice.output.find("shard 2 of 3 found twice"), std::string::npos) << twice.output;
  // Another run's shard (other tessellation) is refused, naming the difference.
  ASSERT_EQ(shard(dir / "c", "1/3", {"--tess", "6"}).status, 0);
  hs_test::CliRun other = hs_test::runCli("merge " + dir / "a" + " " + dir / "c");
  EXPECT_EQ(other.status, 1);
  EXPECT_NE(other.output.find("not the same run"), std::string::npos) << other.output;
  EXPECT_NE(other.output.find("tess"), std::string::npos) << other.output;
  // Nothing was merged or removed.
  EXPECT_FALSE(fs::exists(dir / "a/manifest.jsonl"));
  EXPECT_TRUE(fs::exists(dir / "a/manifest-shard-00000-of-00003.jsonl"));
}

TEST(Runs, ALogIntoAClosedPipeNeverKillsTheRun) {
  // stderr into a pipe whose reader is gone: the progress lines fail with EPIPE, the run goes
  // on (SIGPIPE ignored) and completes.
  TempDir dir;
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  ::close(fds[0]);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(fds[1], 2);
    ::dup2(fds[1], 1);
    const std::string out = dir / "o";
    const std::string poses = hs_test::dataFile("gestures.csv");
    ::execl(HANDSYNTH_CLI, HANDSYNTH_CLI, "generate", "--poses", poses.c_str(), "--out",
            out.c_str(), "--backend", "tbb", (char*)nullptr);
    ::_exit(127);
  }
  ::close(fds[1]);
  const hs_test::Exit e = hs_test::waitFor(pid);
  EXPECT_TRUE(e.exited) << "signal " << e.signal;
  EXPECT_EQ(e.status, 0);
  EXPECT_EQ(manifestLines(dir / "o/manifest.jsonl"), 13u);
}

// A sampled run of `count` poses (meshes as PLY, no maps), seed `seed`, into `out`; `extra`
// flags after it.
std::string sampledRun(const std::string& out, int seed, size_t count = 24,
                       const std::string& extra = "") {
  return "generate --sample uniform --count " + std::to_string(count) + " --seed " +
         std::to_string(seed) + " --mesh ply --maps none --backend tbb --quiet --chunk 8 --out " +
         out + (extra.empty() ? "" : " " + extra);
}

TEST(Runs, AnotherShardLayoutNeverTouchesAFinishedRun) {
  // A directory holding another run, in any shard layout, is refused (nothing changes) unless
  // --overwrite; shards of the same run share it.
  TempDir dir;
  const std::string d = dir / "d", e = dir / "e";
  ASSERT_EQ(hs_test::runCli(sampledRun(d, 1, 24, "--shard 0/2")).status, 0);
  ASSERT_EQ(hs_test::runCli(sampledRun(d, 1, 24, "--shard 1/2")).status, 0); // a sibling
  ASSERT_EQ(hs_test::runCli(sampledRun(e, 1)).status, 0);
  const auto d_before = tree(d), e_before = tree(e);
  struct Case {
    std::string dir, extra;
    int seed;
  };
  for (const Case& c : {Case{d, "", 2}, Case{d, "--shard 0/3", 2}, Case{d, "--shard 0/1", 2},
                        Case{e, "--shard 0/2", 2}, Case{e, "--shard 0/2", 1},
                        Case{e, "--shard 1/2 --resume", 1}, Case{d, "--resume", 1}}) {
    SCOPED_TRACE(c.dir + " " + c.extra + " seed " + std::to_string(c.seed));
    hs_test::CliRun r = hs_test::runCli(sampledRun(c.dir, c.seed, 24, c.extra));
    EXPECT_EQ(r.status, 1) << r.output;
    EXPECT_NE(r.output.find("holds the outputs of another run"), std::string::npos) << r.output;
  }
  EXPECT_TRUE(tree(d) == d_before) << "the shards were touched";
  EXPECT_TRUE(tree(e) == e_before) << "the finished run was touched";
  // A shard of another run beside a shard: refused too.
  const std::string f = dir / "f";
  ASSERT_EQ(hs_test::runCli(sampledRun(f, 1, 24, "--shard 0/2")).status, 0);
  const auto f_before = tree(f);
  EXPECT_EQ(hs_test::runCli(sampledRun(f, 2, 24, "--shard 1/2")).status, 1);
  EXPECT_TRUE(tree(f) == f_before);
  // --overwrite replaces whatever run is there: the directory is then a fresh run's.
  hs_test::CliRun o = hs_test::runCli(sampledRun(d, 2, 24, "--overwrite"));
  ASSERT_EQ(o.status, 0) << o.output;
  ASSERT_EQ(hs_test::runCli(sampledRun(dir / "fresh", 2)).status, 0);
  EXPECT_EQ(treeDifference(dir / "fresh", d), "");
  hs_test::CliRun o2 = hs_test::runCli(sampledRun(e, 2, 24, "--shard 0/2 --overwrite"));
  ASSERT_EQ(o2.status, 0) << o2.output;
  ASSERT_EQ(hs_test::runCli(sampledRun(dir / "fresh0", 2, 24, "--shard 0/2")).status, 0);
  EXPECT_EQ(treeDifference(dir / "fresh0", e), "");
}

TEST(Runs, OverwriteRemovesExactlyTheOldRunsFiles) {
  // Files of no run in the folders a run writes into (names starting with digits, another
  // extension, a batch file's name beside a run without batch files) stay, byte for byte.
  TempDir dir;
  const std::string out = dir / "o";
  auto args = [&](const std::string& o, size_t n) {
    return "generate --poses " + posesHead(dir, n) + " --mesh ply --camera back --size 64x64 " +
           "--preview --backend tbb --quiet --chunk 8 --out " + o;
  };
  ASSERT_EQ(hs_test::runCli(args(out, 20)).status, 0);
  const std::map<std::string, std::string> users = {{"maps/20240101_holiday.exr", "a holiday"},
                                                    {"previews/000123_mine.png", "mine"},
                                                    {"maps/999999.exr", "nines"},
                                                    {"vertices.npy", "my vertices"},
                                                    {"meshes/000005.ply.bak", "a backup"},
                                                    {"meshes/0000001.ply", "seven digits"},
                                                    {"meshes/000019_notes.txt", "notes"},
                                                    {"manifest.jsonl.old", "old"}};
  for (const auto& [rel, bytes] : users) hs_test::writeBytes(out + "/" + rel, bytes);
  hs_test::CliRun r = hs_test::runCli(args(out, 10) + " --overwrite");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const auto& [rel, bytes] : users) {
    ASSERT_TRUE(fs::exists(out + "/" + rel)) << rel << " was removed";
    EXPECT_EQ(hs_test::readBytes(out + "/" + rel), bytes) << rel;
    fs::remove(out + "/" + rel);
  }
  ASSERT_EQ(hs_test::runCli(args(dir / "fresh", 10)).status, 0);
  EXPECT_EQ(treeDifference(dir / "fresh", out), "");
}

// Three shards of `poses`, each in its own directory under `root` (a0, a1, a2).
std::vector<std::string> ownShards(const std::string& root, const std::string& poses) {
  std::vector<std::string> dirs;
  for (int i = 0; i < 3; ++i) {
    dirs.push_back(root + "/a" + std::to_string(i));
    std::vector<std::string> args = runArgs(poses, dirs.back());
    args.insert(args.end(), {"--shard", std::to_string(i) + "/3"});
    EXPECT_EQ(hs_test::runCli(argsText(args)).status, 0);
  }
  return dirs;
}

std::string mergeArgs(const std::string& out, const std::vector<std::string>& dirs) {
  std::string s = "merge --out " + out;
  for (const std::string& d : dirs) s += " " + d;
  return s;
}

// Regular files under the directories (hidden ones too), keyed by directory.
std::map<std::string, std::string> trees(const std::vector<std::string>& dirs) {
  std::map<std::string, std::string> all;
  for (const std::string& d : dirs)
    for (auto& [rel, bytes] : tree(d)) all[d + "/" + rel] = std::move(bytes);
  return all;
}

TEST(Runs, AMergeThatFailsChangesNothingAndTheNextOneSucceeds) {
  TempDir dir;
  const std::string poses = posesHead(dir, 30);
  ASSERT_EQ(hs_test::runCli(argsText(runArgs(poses, dir / "whole"))).status, 0);
  // A truncated array of the last shard is found before any file moves.
  {
    const std::vector<std::string> shards = ownShards(dir / "t", poses);
    const std::string array = shards[2] + "/vertices-shard-00002-of-00003.npy";
    fs::resize_file(array, fs::file_size(array) - 1000);
    const auto before = trees(shards);
    hs_test::CliRun m = hs_test::runCli(mergeArgs(dir / "tm", shards));
    EXPECT_EQ(m.status, 1);
    EXPECT_NE(m.output.find("vertices-shard-00002-of-00003.npy: truncated"), std::string::npos)
        << m.output;
    EXPECT_TRUE(trees(shards) == before) << "a failed merge changed the shards";
    EXPECT_FALSE(fs::exists(dir / "tm/manifest.jsonl"));
  }
  // A write that fails after the files moved (a file size limit, as a full disk): the files go
  // back, nothing is left in the merged directory, and the next merge makes the single run.
  {
    const std::vector<std::string> shards = ownShards(dir / "f", poses);
    const auto before = trees(shards);
    const std::string out = dir / "fm";
    std::vector<std::string> argv = {"/bin/sh",
                                     "-c",
                                     "trap '' XFSZ; ulimit -f 3000 && exec \"$@\"",
                                     "sh",
                                     HANDSYNTH_CLI,
                                     "merge",
                                     "--out",
                                     out};
    argv.insert(argv.end(), shards.begin(), shards.end());
    const hs_test::Exit e = hs_test::waitFor(hs_test::spawn(argv, dir / "f.log"));
    const std::string log = hs_test::readBytes(dir / "f.log");
    EXPECT_TRUE(e.exited) << log;
    EXPECT_EQ(e.status, 1) << log;
    EXPECT_NE(log.find("nothing changed"), std::string::npos) << log;
    EXPECT_TRUE(trees(shards) == before) << "a failed merge changed the shards: " << log;
    for (const auto& [rel, bytes] : tree(out))
      EXPECT_EQ(rel, ".handsynth.lock") << "left in the merged directory";
    hs_test::CliRun m = hs_test::runCli(mergeArgs(out, shards));
    ASSERT_EQ(m.status, 0) << m.output;
    EXPECT_EQ(treeDifference(dir / "whole", out), "");
  }
}

TEST(Runs, AKilledMergeIsFinishedByTheNextOne) {
  // SIGKILL at a series of moments of a merge (from its start to its end); every time, the
  // same merge again makes exactly the single run and leaves no shard file behind.
  TempDir dir;
  const std::string poses = posesHead(dir, 48);
  ASSERT_EQ(hs_test::runCli(argsText(runArgs(poses, dir / "whole"))).status, 0);
  const std::vector<std::string> templ = ownShards(dir / "template", poses);
  size_t killed = 0;
  for (int delay_us = 0, round = 0; round < 40; delay_us += 1500 + delay_us / 4, ++round) {
    SCOPED_TRACE("kill after " + std::to_string(delay_us) + " us");
    const std::string root = dir / ("r" + std::to_string(round));
    std::vector<std::string> shards;
    for (size_t i = 0; i < templ.size(); ++i) {
      shards.push_back(root + "/a" + std::to_string(i));
      fs::create_directories(shards.back());
      fs::copy(templ[i], shards.back(), fs::copy_options::recursive);
    }
    const std::string out = root + "/m";
    std::vector<std::string> argv = {HANDSYNTH_CLI, "merge", "--out", out};
    argv.insert(argv.end(), shards.begin(), shards.end());
    const pid_t pid = hs_test::spawn(argv, root + "/log");
    std::this_thread::sleep_for(std::chrono::microseconds(delay_us));
    ::kill(pid, SIGKILL);
    const hs_test::Exit e = hs_test::waitFor(pid);
    if (e.exited) { // it finished before the kill: later moments are not needed
      ASSERT_EQ(e.status, 0) << hs_test::readBytes(root + "/log");
      EXPECT_EQ(treeDifference(dir / "whole", out), "");
      break;
    }
    ++killed;
    hs_test::CliRun m = hs_test::runCli(mergeArgs(out, shards));
    ASSERT_EQ(m.status, 0) << m.output;
    EXPECT_EQ(treeDifference(dir / "whole", out), "");
    for (const auto& [path, bytes] : trees(shards)) ADD_FAILURE() << "left behind: " << path;
  }
  EXPECT_GE(killed, 2u) << "no merge was cut short: nothing was tested";
  std::printf("merges cut short: %zu\n", killed);
}

// Starts argv, waits for it, and returns its peak resident memory in KiB (and its exit).
long peakRssKib(const std::vector<std::string>& argv, const std::string& log, hs_test::Exit* exit) {
  const pid_t pid = hs_test::spawn(argv, log);
  int raw = 0;
  struct rusage usage {};
  while (::wait4(pid, &raw, 0, &usage) < 0 && errno == EINTR) {
  }
  exit->exited = WIFEXITED(raw);
  exit->status = exit->exited ? WEXITSTATUS(raw) : -1;
  return usage.ru_maxrss;
}

std::vector<std::string> words(const std::string& text) {
  std::vector<std::string> out = {HANDSYNTH_CLI};
  std::istringstream in(text);
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

TEST(Runs, ResumeAndOverwriteReadTheManifestInPieces) {
  // Memory of --resume and --overwrite does not grow with the manifest: an 80 MB manifest
  // (8,000 records padded to 10 KB) costs them no more than a fresh run plus 40 MiB.
#if defined(__SANITIZE_ADDRESS__)
  // Under AddressSanitizer the peak is its allocator's (redzones, quarantine, per-thread
  // caches), not the program's: one CI machine measured 231 MB for what the release build
  // (where this runs, in the main stage) keeps under 96 MB.
  GTEST_SKIP() << "memory is measured in the release build, not under AddressSanitizer";
#endif
  TempDir dir;
  const size_t listed = 8000;
  const std::string out = dir / "big";
  const std::string cmd = sampledRun(out, 5, listed + 8);
  hs_test::Exit e;
  const long fresh = peakRssKib(words(sampledRun(dir / "fresh", 5, 16)), dir / "log", &e);
  ASSERT_EQ(e.status, 0) << hs_test::readBytes(dir / "log");
  // The run's record, then a manifest of `listed` complete records.
  const hs_test::Exit cut =
      interruptAfter(words(cmd), dir / "log", out + "/manifest.jsonl", 8, SIGTERM);
  ASSERT_TRUE(cut.exited) << hs_test::readBytes(dir / "log");
  {
    std::ofstream m(out + "/manifest.jsonl", std::ios::trunc);
    const std::string pad(10000, 'x');
    for (size_t i = 0; i < listed; ++i)
      m << "{\"index\":" << i << ",\"draws\":1,\"pad\":\"" << pad << "\"}\n";
  }
  const long resumed = peakRssKib(words(cmd + " --resume"), dir / "log", &e);
  ASSERT_EQ(e.status, 0) << hs_test::readBytes(dir / "log");
  EXPECT_EQ(manifestLines(out + "/manifest.jsonl"), listed + 8);
  EXPECT_LT(resumed, fresh + 40 * 1024) << "KiB; a fresh run: " << fresh;
  const long overwritten =
      peakRssKib(words(sampledRun(out, 6, 8) + " --overwrite"), dir / "log", &e);
  ASSERT_EQ(e.status, 0) << hs_test::readBytes(dir / "log");
  EXPECT_LT(overwritten, fresh + 40 * 1024) << "KiB; a fresh run: " << fresh;
}

TEST(Runs, AOneShardRunIsMergedAndReported) {
  // --shard 0/1 (a one-task array) is the whole run: merge has nothing to do and succeeds,
  // status reports it; an interrupted whole run reports its progress.
  TempDir dir;
  const std::string poses = poses120(dir);
  std::vector<std::string> one = runArgs(poses, dir / "one");
  one.insert(one.end(), {"--shard", "0/1"});
  ASSERT_EQ(hs_test::runCli(argsText(one)).status, 0);
  const auto before = tree(dir / "one");
  hs_test::CliRun st = hs_test::runCli("status " + dir / "one");
  EXPECT_EQ(st.status, 0) << st.output;
  EXPECT_NE(st.output.find("120 of 120 poses"), std::string::npos) << st.output;
  EXPECT_NE(st.output.find("complete"), std::string::npos) << st.output;
  hs_test::CliRun m = hs_test::runCli("merge " + dir / "one");
  EXPECT_EQ(m.status, 0) << m.output;
  EXPECT_TRUE(tree(dir / "one") == before);
  const std::string cut = dir / "cut";
  const hs_test::Exit e =
      interruptAfter(runArgs(poses, cut), dir / "log", cut + "/manifest.jsonl", 16, SIGTERM);
  ASSERT_TRUE(e.exited) << hs_test::readBytes(dir / "log");
  const size_t done = manifestLines(cut + "/manifest.jsonl");
  hs_test::CliRun st2 = hs_test::runCli("status " + cut);
  EXPECT_EQ(st2.status, 0) << st2.output;
  EXPECT_NE(st2.output.find(std::to_string(done) + " of 120 poses"), std::string::npos)
      << st2.output;
  EXPECT_NE(st2.output.find("missing from pose " + std::to_string(done)), std::string::npos)
      << st2.output;
  hs_test::CliRun m2 = hs_test::runCli("merge " + cut);
  EXPECT_EQ(m2.status, 1) << m2.output;
  EXPECT_NE(m2.output.find("incomplete"), std::string::npos) << m2.output;
}

TEST(Runs, AMergeOfAWholeRunChecksThatNoRunIsWritingIt) {
  // Merging a directory that holds one whole run changes nothing, but only once no run holds
  // its lock; the note a killed writer left in the lock is cleared as by any run that ends.
  TempDir dir;
  const std::string poses = posesHead(dir, 16);
  ASSERT_EQ(hs_test::runCli(argsText(runArgs(poses, dir / "one"))).status, 0);
  const auto before = tree(dir / "one");
  ASSERT_EQ(before.at(".handsynth.lock"), "") << "a finished run leaves its lock empty";
  {
    hs::RunLock writer(dir / "one", ".handsynth.lock");
    hs_test::CliRun m = hs_test::runCli("merge " + dir / "one");
    EXPECT_EQ(m.status, 1) << m.output;
    EXPECT_NE(m.output.find("another handsynth run holds"), std::string::npos) << m.output;
  }
  {
    std::ofstream note(dir / "one/.handsynth.lock", std::ios::trunc);
    note << "pid 1 on elsewhere since 2026-01-01T00:00:00Z\n";
  }
  hs_test::CliRun m = hs_test::runCli("merge " + dir / "one");
  EXPECT_EQ(m.status, 0) << m.output;
  EXPECT_TRUE(tree(dir / "one") == before) << "the killed writer's note is still in the lock";
}

TEST(Runs, AResumeRefusalNamesTheChangedNestedField) {
  TempDir dir;
  ASSERT_EQ(hs_test::runCli(sampledRun(dir / "o", 1, 8)).status, 0);
  hs_test::CliRun r = hs_test::runCli(sampledRun(dir / "o", 2, 8, "--resume"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("sampler.seed: 1 -> 2"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("\"mode\""), std::string::npos) << "the whole object: " << r.output;
  hs_test::CliRun r2 = hs_test::runCli(
      "generate --sample uniform --count 8 --seed 1 --mesh obj --maps none --backend tbb "
      "--quiet --chunk 8 --resume --out " +
      dir / "o");
  EXPECT_EQ(r2.status, 1);
  EXPECT_NE(r2.output.find("outputs.mesh: 0 -> 1"), std::string::npos) << r2.output;
}

TEST(Runs, EveryOutputIsMergedFromOwnDirectoriesAndOverwritten) {
  // Every per-pose and per-view file kind, in shards in their own directories: the merge moves
  // each in (the single run byte for byte); --overwrite of a killed run leaves none behind.
  TempDir dir;
  const std::string poses = posesHead(dir, 24);
  auto args = [&](const std::string& out, const std::string& extra) {
    return "generate --poses " + poses +
           " --mesh ply --controlnets --geometry-image --maps exr,png16,depth-exr --preview "
           "--preview-keypoints --camera back,palm --size 48x48 --tess 4 --backend tbb --quiet "
           "--chunk 4 --out " +
           out + extra;
  };
  ASSERT_EQ(hs_test::runCli(args(dir / "whole", "")).status, 0);
  std::vector<std::string> shards;
  for (int i = 0; i < 3; ++i) {
    shards.push_back(dir / ("s" + std::to_string(i)));
    hs_test::CliRun r =
        hs_test::runCli(args(shards.back(), " --shard " + std::to_string(i) + "/3"));
    ASSERT_EQ(r.status, 0) << r.output;
  }
  hs_test::CliRun m = hs_test::runCli(mergeArgs(dir / "merged", shards));
  ASSERT_EQ(m.status, 0) << m.output;
  EXPECT_EQ(treeDifference(dir / "whole", dir / "merged"), "");
  const std::string out = dir / "killed";
  std::vector<std::string> argv = words(args(out, ""));
  interruptAfter(argv, dir / "log", out + "/manifest.jsonl", 4, SIGKILL);
  hs_test::CliRun o =
      hs_test::runCli("generate --poses " + posesHead(dir, 3) +
                      " --mesh none --maps none --quiet --out " + out + " --overwrite");
  ASSERT_EQ(o.status, 0) << o.output;
  ASSERT_EQ(hs_test::runCli("generate --poses " + posesHead(dir, 3) +
                            " --mesh none --maps none --quiet --out " + dir / "fresh")
                .status,
            0);
  EXPECT_EQ(treeDifference(dir / "fresh", out), "");
}

// dataset.json's "conventions" for several option sets, against text written by hand from the
// documented conventions (docs/conventions.md "Outputs", dataset.json): the keys in order, the
// joints in each documented order, the part names, the PNG depth scale written as an integer
// (1, or 0 without PNG depth).
TEST(Runs, ConventionsAreTheDocumentedTextForEveryOptionSet) {
  auto list = [](const std::vector<std::string>& names) {
    std::string out = "[";
    for (size_t i = 0; i < names.size(); ++i) out += (i ? ",\"" : "\"") + names[i] + "\"";
    return out + "]";
  };
  auto finger = [](const std::string& f, bool tip_first) {
    const std::vector<std::string> base_first = {f + "_mcp", f + "_pip", f + "_dip", f + "_tip"};
    return tip_first ? std::vector<std::string>(base_first.rbegin(), base_first.rend())
                     : base_first;
  };
  const std::vector<std::string> thumb = {"thumb_cmc", "thumb_mcp", "thumb_ip", "thumb_tip"};
  const std::vector<std::string> thumb_tip_first(thumb.rbegin(), thumb.rend());
  auto cat = [](std::vector<std::vector<std::string>> parts) {
    std::vector<std::string> out;
    for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
    return out;
  };
  auto base3 = [](const std::string& f) {
    return std::vector<std::string>{f + "_mcp", f + "_pip", f + "_dip"};
  };
  const std::vector<std::string> mediapipe = cat({{"wrist"},
                                                  thumb,
                                                  finger("index", false),
                                                  finger("middle", false),
                                                  finger("ring", false),
                                                  finger("little", false)});
  // MANO's 16 (wrist; index, middle, pinky, ring, thumb from the base), then the tips.
  const std::vector<std::string> ho3d =
      cat({{"wrist"},
           base3("index"),
           base3("middle"),
           base3("little"),
           base3("ring"),
           {"thumb_cmc", "thumb_mcp", "thumb_ip"},
           {"thumb_tip", "index_tip", "middle_tip", "ring_tip", "little_tip"}});
  // Each finger tip to base, thumb first, then the wrist.
  const std::vector<std::string> interhand = cat({thumb_tip_first,
                                                  finger("index", true),
                                                  finger("middle", true),
                                                  finger("ring", true),
                                                  finger("little", true),
                                                  {"wrist"}});
  // The wrist, then each finger tip to base, thumb first.
  const std::vector<std::string> rhd = cat({{"wrist"},
                                            thumb_tip_first,
                                            finger("index", true),
                                            finger("middle", true),
                                            finger("ring", true),
                                            finger("little", true)});
  std::vector<std::string> parts = {"background", "palm", "thumb_metacarpal", "thumb_proximal",
                                    "thumb_distal"};
  for (const char* f : {"index", "middle", "ring", "little"})
    for (const char* b : {"_proximal", "_middle", "_distal"}) parts.push_back(f + std::string(b));
  for (const char* region : {"forearm", "thenar", "hypothenar"}) parts.push_back(region);

  const std::string mirrored =
      "the right hand mirrored in x (hand space), triangles wound the other way, cameras mirrored";
  auto expected = [&](const std::string& hand, bool depth_exr, const char* png_scale,
                      const std::string& order, const std::vector<std::string>& joints) {
    return std::string("\"conventions\":{") +
           "\"units\":\"millimetres; angles in degrees (dofs)\"," + "\"hand\":\"" + hand + "\"," +
           "\"hand_frame\":\"wrist point 0 at the origin, fingers toward -z, the back of the "
           "hand toward +y, the thumb on the -x side\"," +
           "\"camera\":\"OpenCV: x right, y down, z forward along the optical axis; pixel (i, "
           "j) covers [i, i+1) x [j, j+1), (0, 0) the top-left corner; u = fx x / z + cx\"," +
           "\"camera_from_hand\":\"row-major 4x4 rigid transform taking hand-space points "
           "(mm) to camera space: p_camera = camera_from_hand * p_hand\"," +
           "\"depth\":\"z-depth along the optical axis in mm (not the distance to the camera "
           "centre)\"," +
           "\"depth_background\":\"EXR Z: +infinity; 16-bit PNG: 0\"," +
           (depth_exr ? "\"depth_exr\":\"maps/<index>_<camera>_depth.exr (the view's "
                        "depth_exr): one FLOAT channel Y equal to the map file's Z (mm, "
                        "+infinity background), for image readers that take only R, G, B, A "
                        "or Y (OpenCV)\","
                      : "") +
           "\"depth_png16_scale_mm\":" + png_scale + "," +
           "\"normals\":\"unit, camera space (EXR N.X N.Y N.Z); background 0, 0, 0\"," +
           "\"joint_order\":\"" + order + "\"," + "\"joints\":" + list(joints) + "," +
           "\"keypoints\":\"joint centres; the five tips on the skin (the tip caps' apexes); "
           "2-D keypoints in pixels, visible = not occluded in the view's depth map\"," +
           "\"part_ids\":" + list(parts) + "}";
  };
  hs::OutputOptions plain; // maps only
  hs::OutputOptions all = plain;
  all.depth_png16 = all.depth_exr = true;
  hs::OutputOptions png = plain;
  png.depth_png16 = true;
  EXPECT_EQ(hs::conventionsJson(plain, hs::HandSide::kRight, "mediapipe21"),
            expected("right", false, "0", "mediapipe21", mediapipe));
  EXPECT_EQ(hs::conventionsJson(all, hs::HandSide::kLeft, "ho3d21"),
            expected("left: " + mirrored, true, "1", "ho3d21", ho3d));
  EXPECT_EQ(hs::conventionsJson(png, hs::HandSide::kBoth, "interhand21"),
            expected("both: per pose (the record's side); a left hand is " +
                         mirrored.substr(0, mirrored.find(" (hand space)")) +
                         ", triangles wound the other way, cameras mirrored",
                     false, "1", "interhand21", interhand));
  EXPECT_EQ(hs::conventionsJson(plain, hs::HandSide::kRight, "rhd21"),
            expected("right", false, "0", "rhd21", rhd));
  EXPECT_THROW(hs::conventionsJson(plain, hs::HandSide::kRight, "bogus"), hs::Error);
}

} // namespace
