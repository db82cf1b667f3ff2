// Durability of the outputs: after a kill -9 the manifest lists exactly complete poses (and the
// batched .npy arrays hold every listed row), a write that fails (RLIMIT_FSIZE: EFBIG, as a full
// disk would) never leaves a truncated file under its final name, AtomicFile never renames a
// file whose write failed, AppendFile cuts a failed record back, and `--out ''` writes nothing.
#include "host/io/mesh_io.h"
#include "host/job/generate.h"
#include "host/model/topology.h"
#include "host/util/error.h"
#include "host/util/file_util.h"
#include "host/util/npy.h"
#include "tests/test_support.h"

#include <Imath/ImathBox.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <functional>
#include <sstream>
#include <string>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;

namespace {

using hs_test::readBytes;
using hs_test::TempDir;
using hs_test::waitLimit;

// ---------------------------------------------------------------------------------------------
// Child processes.

using hs_test::Exit;
using hs_test::spawn;
using hs_test::waitFor;

// Runs `fn` in a forked child (for process-wide limits such as RLIMIT_FSIZE) and returns what it
// returned: "" for success, else a description of the failed check. An exception in the child
// is reported as a failure too.
std::string inChild(const std::function<std::string()>& fn) {
  int fds[2];
  if (::pipe(fds) != 0) return "pipe failed";
  pid_t pid = ::fork();
  if (pid < 0) return "fork failed";
  if (pid == 0) {
    ::close(fds[0]);
    std::string result;
    try {
      result = fn();
    } catch (const std::exception& e) {
      result = std::string("unexpected exception: ") + e.what();
    } catch (...) {
      result = "unexpected exception";
    }
    const char* p = result.data();
    size_t left = result.size();
    while (left > 0) {
      ssize_t n = ::write(fds[1], p, left);
      if (n <= 0) break;
      p += n, left -= size_t(n);
    }
    ::_exit(result.empty() ? 0 : 1);
  }
  ::close(fds[1]);
  std::string message;
  char buf[4096];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) != 0;) {
    if (n < 0) {
      if (errno == EINTR) continue;
      break;
    }
    message.append(buf, size_t(n));
  }
  ::close(fds[0]);
  Exit e = waitFor(pid);
  if (!e.exited) return "child killed by signal " + std::to_string(e.signal) + ": " + message;
  if (e.status != 0 && message.empty()) return "child exit " + std::to_string(e.status);
  return message;
}

// In the child: files may grow to `bytes`; a write past it fails with EFBIG (SIGXFSZ ignored).
void limitFileSize(rlim_t bytes) {
  std::signal(SIGXFSZ, SIG_IGN);
  struct rlimit lim {
    bytes, bytes
  };
  ::setrlimit(RLIMIT_FSIZE, &lim);
}

// ---------------------------------------------------------------------------------------------
// Inputs and output checks.

// data/poses.csv repeated `times` times (ids made unique): a pose file of times * 1000 rows.
std::string writeBigPoseFile(const TempDir& tmp, int times) {
  const std::string src = readBytes(hs_test::dataFile("poses.csv"));
  std::istringstream in(src);
  std::string header, line;
  std::getline(in, header);
  std::vector<std::string> rows;
  while (std::getline(in, line))
    if (!line.empty()) rows.push_back(line);
  std::string csv = header + "\n";
  for (int t = 0; t < times; ++t)
    for (const std::string& row : rows) {
      const size_t comma = row.find(',');
      csv += row.substr(0, comma) + "-r" + std::to_string(t) + row.substr(comma) + "\n";
    }
  const std::string path = tmp / "big.csv";
  hs_test::writeBytes(path, csv);
  return path;
}

size_t bigPoseCount(int times) {
  const std::string src = readBytes(hs_test::dataFile("poses.csv"));
  size_t rows = 0;
  std::istringstream in(src);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) rows += !line.empty();
  return rows * size_t(times);
}

// The manifest's records; a failure if a line is not complete JSON or the file does not end
// with a newline (an empty file is fine).
// The manifest's records: its complete lines. A process killed (SIGKILL, power cut) while
// appending a chunk can leave a torn tail: bytes after the last '\n' that are the start of a
// record. That is the only partial thing a kill can leave (docs/conventions.md "Outputs"); `torn`
// receives it, and when `torn` is null none is allowed.
std::vector<nlohmann::json> readManifest(const std::string& path, std::string* torn = nullptr) {
  std::vector<nlohmann::json> records;
  const std::string bytes = readBytes(path);
  const size_t end = bytes.rfind('\n') == std::string::npos ? 0 : bytes.rfind('\n') + 1;
  const std::string tail = bytes.substr(end);
  if (torn) {
    *torn = tail;
    if (!tail.empty()) {
      EXPECT_EQ(tail.rfind("{\"index\":", 0), 0u) << path << ": torn tail is not a record start";
      EXPECT_FALSE(nlohmann::json::accept(tail))
          << path << ": a complete record without its newline";
    }
  } else {
    EXPECT_TRUE(tail.empty()) << path << " ends in a partial record";
  }
  size_t start = 0;
  for (size_t nl; (nl = bytes.find('\n', start)) != std::string::npos; start = nl + 1) {
    const std::string line = bytes.substr(start, nl - start);
    try {
      records.push_back(nlohmann::json::parse(line));
    } catch (const std::exception& e) {
      ADD_FAILURE() << path << " line " << records.size() + 1 << " is not complete JSON ("
                    << e.what() << "): " << line.substr(0, 200);
      return records;
    }
  }
  return records;
}

std::string indexName(size_t index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06zu", index);
  return buf;
}

// "" if `path` is a complete EXR map (magic, header, every scanline readable), else why not.
std::string exrProblem(const std::string& path) {
  const std::string bytes = readBytes(path);
  if (bytes.size() < 4 || bytes.compare(0, 4, "\x76\x2f\x31\x01") != 0) return "bad EXR magic";
  try {
    Imf::InputFile in(path.c_str());
    if (!in.isComplete()) return "EXR incomplete";
    const Imath::Box2i dw = in.header().dataWindow();
    const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
    std::vector<float> z(size_t(w) * size_t(h));
    Imf::FrameBuffer fb;
    fb.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(z.data()), 4, 4 * size_t(w)));
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// "" if the per-pose file at `path` (relative to `out`) is complete, judged by its kind.
std::string perPoseFileProblem(const std::string& out, const std::string& rel, size_t vertices) {
  const std::string path = out + "/" + rel;
  if (!fs::exists(path)) return "missing";
  // The batched arrays grow in place; expectNpyBatchCoversRecords checks them.
  if (rel == "vertices.npy" || rel == "normals.npy") return "";
  const std::string ext = fs::path(rel).extension().string();
  try {
    if (ext == ".ply") {
      hs::MeshData mesh = hs::readPly(path);
      if (vertices && mesh.positions.size() != vertices * 3) return "wrong vertex count";
      if (mesh.indices.empty()) return "no faces";
    } else if (ext == ".json") {
      nlohmann::json j = nlohmann::json::parse(readBytes(path));
      if (j["joints"].size() != 21u) return "control net without 21 joints";
    } else if (ext == ".exr") {
      return exrProblem(path);
    } else if (ext == ".npy") {
      hs::readNpy(path); // whole arrays written atomically (faces, part ids)
    }
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

// Every file under `out` whose name is final (not a temporary) and that is written whole
// (temporary + rename) must read completely: after any stop, a file is whole or absent.
void expectEveryFinalFileComplete(const std::string& out, size_t vertices) {
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), out).string();
    if (rel.find(".tmp.") != std::string::npos) continue;
    if (rel == "manifest.jsonl" || rel == "vertices.npy" || rel == "normals.npy") continue;
    if (rel == "run.json" || rel == ".handsynth.lock") continue; // the run's, not a pose's
    EXPECT_EQ(perPoseFileProblem(out, rel, vertices), "") << rel;
  }
}

std::vector<std::string> temporariesUnder(const std::string& out) {
  std::vector<std::string> found;
  for (const auto& e : fs::recursive_directory_iterator(out))
    if (e.path().filename().string().find(".tmp.") != std::string::npos)
      found.push_back(e.path().string());
  return found;
}

// Every record lists index i (in order) and files that exist and read completely.
void expectRecordsComplete(const std::vector<nlohmann::json>& records, const std::string& out,
                           size_t vertices) {
  for (size_t i = 0; i < records.size(); ++i) {
    const nlohmann::json& rec = records[i];
    ASSERT_TRUE(rec.is_object()) << "record " << i;
    ASSERT_EQ(rec.value("index", size_t(-1)), i) << "records out of order";
    ASSERT_TRUE(rec.contains("files")) << "record " << i;
    for (const auto& [key, value] : rec["files"].items()) {
      const std::string rel = value.get<std::string>();
      EXPECT_EQ(perPoseFileProblem(out, rel, vertices), "") << "record " << i << " " << rel;
      if (key == "mesh") {
        EXPECT_EQ(rel, "meshes/" + indexName(i) + ".ply");
      }
    }
    if (rec.contains("views"))
      for (const auto& view : rec["views"]) {
        if (!view.contains("file")) continue; // --maps none: the view is recorded, no file
        const std::string rel = view["file"].get<std::string>();
        EXPECT_EQ(perPoseFileProblem(out, rel, vertices), "") << "record " << i << " " << rel;
      }
  }
}

// Checks of vertices.npy / normals.npy against the manifest records: the header counts every
// listed row, the file holds the rows its header counts, the listed rows are real data.
void expectNpyBatchCoversRecords(const std::string& path, const std::vector<nlohmann::json>& recs,
                                 size_t vertices, bool unit_rows) {
  const std::string bytes = readBytes(path);
  ASSERT_GE(bytes.size(), 128u) << path;
  hs::NpyHeader h;
  try {
    h = hs::parseNpyHeader(path, bytes.data(), 128, false);
  } catch (const std::exception& e) {
    FAIL() << path << ": header does not parse: " << e.what();
  }
  EXPECT_EQ(h.data_offset, 128u) << path;
  ASSERT_EQ(h.shape.size(), 3u) << path;
  EXPECT_EQ(h.shape[1], vertices) << path;
  EXPECT_EQ(h.shape[2], 3u) << path;
  EXPECT_GE(h.shape[0], recs.size()) << path << ": the header counts fewer rows than listed";
  const size_t row_bytes = vertices * 3 * sizeof(float);
  ASSERT_GE(bytes.size(), h.data_offset + h.shape[0] * row_bytes)
      << path << ": fewer rows on disk than the header counts";
  for (const nlohmann::json& rec : recs) {
    ASSERT_TRUE(rec.contains("npy_row"));
    const size_t row = rec["npy_row"].get<size_t>();
    EXPECT_EQ(row, rec["index"].get<size_t>());
    ASSERT_LT(row, h.shape[0]) << path;
    const float* v = reinterpret_cast<const float*>(bytes.data() + h.data_offset + row * row_bytes);
    bool nonzero = false;
    for (size_t k = 0; k < vertices; ++k) {
      const float x = v[3 * k], y = v[3 * k + 1], z = v[3 * k + 2];
      ASSERT_TRUE(std::isfinite(x) && std::isfinite(y) && std::isfinite(z)) << path << " " << row;
      nonzero |= x != 0 || y != 0 || z != 0;
      if (unit_rows) {
        ASSERT_NEAR(std::sqrt(x * x + y * y + z * z), 1.0, 1e-3) << path << " row " << row;
      }
    }
    EXPECT_TRUE(nonzero) << path << ": row " << row << " is all zeros";
  }
}

// ---------------------------------------------------------------------------------------------
// 1. kill -9 mid-run.

struct KillResult {
  std::vector<nlohmann::json> records;
  std::string out, log;
};

// Runs generate on a big pose file with `extra` options, kills it with SIGKILL once the manifest
// lists `min_lines` poses, and returns the manifest records.
void killMidRun(const TempDir& tmp, const std::vector<std::string>& extra, size_t total,
                const std::string& poses, size_t min_lines, KillResult& result) {
  result.out = tmp / "out";
  result.log = tmp / "log.txt";
  std::vector<std::string> argv = {HANDSYNTH_CLI, "generate", "--poses", poses, "--out", result.out,
                                   "--chunk", "16", "--quiet",
                                   // No OpenCL: a kill must not land in PoCL's kernel cache.
                                   "--backend", "tbb"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  const pid_t pid = spawn(argv, result.log);
  ASSERT_GT(pid, 0);
  const std::string manifest = result.out + "/manifest.jsonl";
  const auto deadline = std::chrono::steady_clock::now() + waitLimit(8);
  bool ready = false, exited = false;
  Exit early;
  while (std::chrono::steady_clock::now() < deadline) {
    if (hs_test::manifestLines(manifest) >= min_lines) {
      ready = true;
      break;
    }
    int raw = 0;
    if (::waitpid(pid, &raw, WNOHANG) == pid) {
      exited = true;
      early.exited = WIFEXITED(raw);
      early.status = early.exited ? WEXITSTATUS(raw) : -1;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (!exited) {
    ::kill(pid, SIGKILL);
    Exit e = waitFor(pid);
    EXPECT_EQ(e.signal, SIGKILL) << "the run ended before the kill: " << readBytes(result.log);
  }
  ASSERT_FALSE(exited) << "the run ended (status " << early.status
                       << ") before the kill; output: " << readBytes(result.log);
  ASSERT_TRUE(ready) << "manifest did not reach " << min_lines << " lines in time";
  std::string torn;
  result.records = readManifest(manifest, &torn);
  const size_t k = result.records.size();
  EXPECT_GT(k, 0u);
  // Whole chunks, unless the kill tore the last append (then its complete lines count: every
  // file of that chunk was complete before the append began).
  if (torn.empty()) {
    EXPECT_EQ(k % 16, 0u) << "the manifest lists part of a chunk: " << k;
  }
  EXPECT_LT(k, total) << "the run finished before the kill; use more poses";
}

TEST(Durability, ManifestAfterKill9ListsExactlyCompletePoses) {
  TempDir tmp;
  const int times = 4;
  const std::string poses = writeBigPoseFile(tmp, times);
  const size_t total = bigPoseCount(times);
  const size_t vertices = hs_test::defaultTopology(hs::kDefaultTess).vertex_count;
  KillResult r;
  killMidRun(
      tmp,
      {"--controlnets", "--camera", "back", "--size", "64x64", "--mesh", "ply", "--maps", "exr"},
      total, poses, 32, r);
  if (HasFatalFailure()) return;
  expectRecordsComplete(r.records, r.out, vertices);
  for (const nlohmann::json& rec : r.records) {
    EXPECT_EQ(rec["files"].size(), 2u); // mesh, controlnet
    ASSERT_EQ(rec["views"].size(), 1u);
  }
  // Poses past the listed ones may be on disk (their chunk was not yet recorded), but whatever
  // has its final name is whole: the kill can only leave temporaries partial.
  expectEveryFinalFileComplete(r.out, vertices);
  for (size_t i = 0; i < r.records.size(); ++i) {
    EXPECT_TRUE(fs::exists(r.out + "/meshes/" + indexName(i) + ".ply")) << i;
    EXPECT_TRUE(fs::exists(r.out + "/controlnets/" + indexName(i) + ".json")) << i;
    EXPECT_TRUE(fs::exists(r.out + "/maps/" + indexName(i) + "_back.exr")) << i;
  }
}

TEST(Durability, ManifestAfterKill9WithBatchedNpyCountsEveryListedRow) {
  TempDir tmp;
  const int times = 6;
  const std::string poses = writeBigPoseFile(tmp, times);
  const size_t total = bigPoseCount(times);
  const size_t vertices = hs_test::defaultTopology(hs::kDefaultTess).vertex_count;
  KillResult r;
  killMidRun(tmp, {"--mesh", "npy", "--maps", "none"}, total, poses, 32, r);
  if (HasFatalFailure()) return;
  expectRecordsComplete(r.records, r.out, vertices);
  expectNpyBatchCoversRecords(r.out + "/vertices.npy", r.records, vertices, false);
  expectNpyBatchCoversRecords(r.out + "/normals.npy", r.records, vertices, true);
  expectEveryFinalFileComplete(r.out, vertices);
}

// A kill that lands while a chunk's records are being appended. Linux stops a write(2) to a
// regular file between pages when SIGKILL arrives, so one large append can be cut short: one
// chunk of 4000 poses makes the manifest append about 15 MB long, and the kill is sent as soon as
// its first bytes appear. Whatever the kill leaves must still be whole records.
TEST(Durability, ManifestAfterKill9MidAppendLeavesOnlyATornTail) {
  TempDir tmp;
  const int times = 4;
  const std::string poses = writeBigPoseFile(tmp, times);
  const size_t total = bigPoseCount(times);
  const std::string out = tmp / "out", log = tmp / "log.txt";
  const pid_t pid = spawn({HANDSYNTH_CLI, "generate", "--poses", poses, "--out", out, "--tess", "2",
                           "--mesh", "none", "--maps", "none", "--size", "2x2", "--chunk", "65536",
                           "--quiet", "--backend", "tbb"},
                          log);
  ASSERT_GT(pid, 0);
  const std::string manifest = out + "/manifest.jsonl";
  // Until the chunk's append begins: every view is rasterized for the manifest (2 x 2 pixels
  // here), every pose's penetration measured (at T = 16, whatever the run's T: about 5 s of
  // the 4000 poses here, several times that in a sanitized build) and recorded. The loop
  // yields its core to the run's workers between looks.
  const auto deadline = std::chrono::steady_clock::now() + waitLimit(90);
  bool writing = false, exited = false;
  while (std::chrono::steady_clock::now() < deadline) {
    std::this_thread::yield();
    struct stat st;
    if (::stat(manifest.c_str(), &st) == 0 && st.st_size > 0) {
      writing = true;
      break;
    }
    int raw = 0;
    if (::waitpid(pid, &raw, WNOHANG) == pid) {
      exited = true;
      break;
    }
  }
  bool finished = false; // the one write done and the run ended between the check and the kill
  if (!exited) {
    ::kill(pid, SIGKILL);
    const Exit e = waitFor(pid);
    if (e.signal != SIGKILL) {
      // A loaded machine (ctest -j) can let the run finish first: then it ended normally.
      EXPECT_TRUE(e.exited && e.status == 0) << readBytes(log);
      finished = true;
    }
  }
  ASSERT_FALSE(exited) << "the run ended before the kill: " << readBytes(log);
  ASSERT_TRUE(writing) << "the manifest stayed empty";
  const size_t bytes = fs::file_size(manifest);
  // One 4000-pose chunk, one write: Linux stops a write to a regular file between pages when
  // SIGKILL arrives, so the append may be torn. What must hold: every complete line is a
  // record whose files are complete, in index order, and what follows the last newline is
  // the start of the next record (readers drop it; docs/conventions.md "Outputs").
  std::string torn;
  std::vector<nlohmann::json> records = readManifest(manifest, &torn);
  EXPECT_LE(records.size(), total) << bytes << " bytes after the kill";
  if (records.size() < total && torn.empty()) {
    EXPECT_EQ(records.size(), 0u) << "a partial chunk without a torn tail";
  }
  if (finished) {
    EXPECT_EQ(records.size(), total) << "a run that ended normally lists every pose";
    EXPECT_TRUE(torn.empty());
  }
  expectRecordsComplete(records, out, 0);
}

// ---------------------------------------------------------------------------------------------
// 2. Writes failing with EFBIG (ulimit -f) in the real program.

struct LimitedRun {
  Exit exit;
  std::string output, out;
};

// Runs `handsynth generate ARGS --out OUT` under `ulimit -f blocks` (512-byte blocks), SIGXFSZ
// ignored, so a write past the limit fails with EFBIG.
LimitedRun runUnderFileSizeLimit(const TempDir& tmp, const std::string& name, int blocks,
                                 const std::vector<std::string>& args) {
  LimitedRun r;
  r.out = tmp / name;
  const std::string log = tmp / (name + ".log");
  std::vector<std::string> argv = {
      "/bin/sh",
      "-c",
      "trap '' XFSZ; ulimit -f " + std::to_string(blocks) + " && exec \"$@\"",
      "sh",
      HANDSYNTH_CLI,
      "generate",
      "--out",
      r.out,
      "--quiet",
      "--backend",
      "tbb"};
  argv.insert(argv.end(), args.begin(), args.end());
  pid_t pid = spawn(argv, log);
  r.exit = waitFor(pid);
  r.output = readBytes(log);
  return r;
}

// What must hold after a run stopped by a failed write.
void expectCleanStopAfterFailedWrite(const LimitedRun& r, size_t vertices,
                                     const std::string& failed_file) {
  EXPECT_TRUE(r.exit.exited) << "killed by signal " << r.exit.signal << ": " << r.output;
  EXPECT_EQ(r.exit.status, 1) << r.output;
  EXPECT_NE(r.output.find("write failed"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(failed_file), std::string::npos)
      << "the message should name " << failed_file << ": " << r.output;
  EXPECT_EQ(temporariesUnder(r.out), std::vector<std::string>{});
  expectEveryFinalFileComplete(r.out, vertices);
}

TEST(Durability, FileSizeLimitNeverLeavesATruncatedFileUnderItsFinalName) {
  TempDir tmp;
  const std::string gestures = hs_test::dataFile("gestures.csv");
  const std::string poses = writeBigPoseFile(tmp, 1);
  const int blocks = 200; // 100 KB per file

  {
    // T = 8: every PLY (about 220 KB) is larger than the limit; none may appear.
    SCOPED_TRACE("ply, every mesh too large");
    const size_t v8 = hs_test::defaultTopology(8).vertex_count;
    LimitedRun r = runUnderFileSizeLimit(tmp, "ply8", blocks,
                                         {"--poses", gestures, "--tess", "8", "--chunk", "4"});
    expectCleanStopAfterFailedWrite(r, v8, ".ply");
    EXPECT_NE(r.output.find(r.out + "/meshes/"), std::string::npos) << r.output;
    size_t plys = 0;
    for (const auto& e : fs::directory_iterator(r.out + "/meshes")) plys += e.is_regular_file();
    EXPECT_EQ(plys, 0u) << "a mesh larger than the limit appeared under its final name";
    std::vector<nlohmann::json> records = readManifest(r.out + "/manifest.jsonl");
    EXPECT_TRUE(records.empty());
  }
  {
    // T = 4: meshes (about 62 KB), control nets and 64x64 maps fit, the manifest (a few KB per
    // pose) outgrows the limit after some chunks.
    SCOPED_TRACE("ply, manifest outgrows the limit");
    const size_t v4 = hs_test::defaultTopology(4).vertex_count;
    LimitedRun r = runUnderFileSizeLimit(
        tmp, "ply4", blocks,
        {"--poses", poses, "--tess", "4", "--chunk", "4", "--controlnets", "--size", "64x64"});
    expectCleanStopAfterFailedWrite(r, v4, "manifest.jsonl");
    const std::string manifest = r.out + "/manifest.jsonl";
    std::vector<nlohmann::json> records = readManifest(manifest);
    EXPECT_GT(records.size(), 0u);
    EXPECT_EQ(records.size() % 4, 0u);
    EXPECT_LE(fs::file_size(manifest), size_t(blocks) * 512);
    expectRecordsComplete(records, r.out, v4);
  }
  {
    // --mesh npy, T = 4, chunk 2: vertices.npy (128-byte header + 18 KB per pose) fits 5 rows
    // in 100 KB; the third chunk's rows fail and are cut back, so exactly 4 rows stay listed.
    SCOPED_TRACE("npy, vertices.npy outgrows the limit");
    const size_t v4 = hs_test::defaultTopology(4).vertex_count;
    LimitedRun r = runUnderFileSizeLimit(
        tmp, "npy4", blocks,
        {"--poses", poses, "--tess", "4", "--chunk", "2", "--mesh", "npy", "--maps", "none"});
    expectCleanStopAfterFailedWrite(r, v4, "vertices.npy");
    const size_t row_bytes = v4 * 3 * sizeof(float);
    const size_t fit = (size_t(blocks) * 512 - 128) / row_bytes;
    const size_t listed = fit - fit % 2;
    std::vector<nlohmann::json> records = readManifest(r.out + "/manifest.jsonl");
    EXPECT_EQ(records.size(), listed);
    expectRecordsComplete(records, r.out, v4);
    for (const char* name : {"vertices.npy", "normals.npy"}) {
      const std::string path = r.out + "/" + name;
      expectNpyBatchCoversRecords(path, records, v4, std::string(name) == "normals.npy");
      const std::string bytes = readBytes(path);
      ASSERT_GE(bytes.size(), 128u);
      hs::NpyHeader h = hs::parseNpyHeader(path, bytes.data(), 128, false);
      EXPECT_EQ(h.shape[0], listed) << name;
      // The failed append was cut back: the file ends at the last complete row.
      EXPECT_EQ(bytes.size(), 128 + listed * row_bytes) << name;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 3. AtomicFile under a file size limit.

std::string dirEntries(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename());
  std::sort(names.begin(), names.end());
  std::string s;
  for (const std::string& n : names) s += n + " ";
  return s;
}

// "" if fn throws hs::Error whose message names `path`, else what happened.
template <class Fn>
std::string throwsNaming(const std::string& what, const std::string& path, Fn&& fn) {
  try {
    fn();
  } catch (const hs::Error& e) {
    if (std::string(e.what()).find(path) == std::string::npos)
      return what + ": message does not name the file: " + e.what();
    return "";
  } catch (const std::exception& e) {
    return what + ": threw something other than hs::Error: " + e.what();
  }
  return what + ": did not throw";
}

TEST(Durability, AtomicFileNeverRenamesAfterAFailedWrite) {
  TempDir tmp;
  const std::string dir = tmp.path();
  const std::string result = inChild([&]() -> std::string {
    const size_t limit = 1024;
    limitFileSize(limit);
    const std::string small(500, 's'), medium(2000, 'm'), big(64 * 1024, 'b');

    {
      // Sanity: a file within the limit is committed.
      hs::AtomicFile ok(dir + "/ok.bin");
      ok.write(small);
      ok.commit();
      if (readBytes(dir + "/ok.bin") != small) return "a file within the limit was not written";
    }
    {
      // Buffered: the write fits stdio's buffer, the error shows at commit (fflush/fclose).
      const std::string path = dir + "/buffered.bin";
      std::string why;
      {
        hs::AtomicFile f(path);
        try {
          f.write(medium);
        } catch (const hs::Error&) {
          // Also acceptable: the error surfaced at write; commit must still refuse.
        }
        why = throwsNaming("commit after an over-limit buffered write", path, [&] { f.commit(); });
        if (fs::exists(path)) return "buffered: truncated file renamed into place";
      }
      if (!why.empty()) return why;
      if (fs::exists(path)) return "buffered: file exists after destruction";
    }
    {
      // Unbuffered: one write larger than the limit fails in write(); every later call refuses.
      const std::string path = dir + "/big.bin";
      {
        hs::AtomicFile f(path);
        std::string why = throwsNaming("write past the limit", path, [&] { f.write(big); });
        if (!why.empty()) return why;
        why = throwsNaming("write after a failed write", path, [&] { f.write("x", 1); });
        if (!why.empty()) return why;
        const char hdr[4] = {'H', 'D', 'R', '!'};
        why = throwsNaming("rewriteAt after a failed write", path,
                           [&] { f.rewriteAt(0, hdr, sizeof hdr); });
        if (!why.empty()) return why;
        why = throwsNaming("commit after a failed write", path, [&] { f.commit(); });
        if (!why.empty()) return why;
        why = throwsNaming("second commit after a failed write", path, [&] { f.commit(); });
        if (!why.empty()) return why;
        if (fs::exists(path)) return "big: truncated file renamed into place";
      }
      if (fs::exists(path)) return "big: file exists after destruction";
    }
    {
      // An existing file is left as it was when its replacement fails.
      const std::string path = dir + "/keep.bin";
      const std::string old = "the previous contents\n";
      hs::writeFileAtomic(path, old);
      {
        hs::AtomicFile f(path);
        try {
          f.write(big);
        } catch (const hs::Error&) {
        }
        std::string why = throwsNaming("commit over an existing file", path, [&] { f.commit(); });
        if (!why.empty()) return why;
      }
      if (readBytes(path) != old) return "keep: the existing file was replaced or truncated";
      std::string why = throwsNaming("writeFileAtomic past the limit", path,
                                     [&] { hs::writeFileAtomic(path, big); });
      if (!why.empty()) return why;
      if (readBytes(path) != old) return "keep: writeFileAtomic replaced the existing file";
    }
    const std::string left = dirEntries(dir);
    if (left != "keep.bin ok.bin ") return "files left in the directory: " + left;
    return "";
  });
  EXPECT_EQ(result, "");
}

// ---------------------------------------------------------------------------------------------
// 4. An empty output directory.

TEST(Durability, EmptyOutIsRejected) {
  TempDir cwd, logs;
  // "" + "/manifest.jsonl" is the root's: what a run that took '' for a directory would write.
  const std::vector<std::string> root = {"/manifest.jsonl", "/meshes",       "/maps",
                                         "/controlnets",    "/vertices.npy", "/normals.npy",
                                         "/faces.npy",      "/part_ids.npy"};
  std::vector<bool> existed;
  for (const std::string& p : root) existed.push_back(fs::exists(p));
  auto expectNothingNewAtRoot = [&] {
    for (size_t i = 0; i < root.size(); ++i) {
      if (!existed[i] && fs::exists(root[i])) {
        ADD_FAILURE() << root[i] << " was created";
        std::error_code ec;
        fs::remove_all(root[i], ec); // it did not exist before the run: ours to remove
      }
    }
  };

  const std::string log = logs / "log.txt";
  pid_t pid = spawn({HANDSYNTH_CLI, "generate", "--poses", hs_test::dataFile("gestures.csv"),
                     "--out", "", "--controlnets", "--backend", "tbb"},
                    log, cwd.path());
  Exit e = waitFor(pid);
  const std::string output = readBytes(log);
  EXPECT_TRUE(e.exited);
  EXPECT_EQ(e.status, 1) << output;
  EXPECT_NE(output.find("--out"), std::string::npos) << output;
  EXPECT_NE(output.find("empty"), std::string::npos) << output;
  EXPECT_EQ(cwd.entries(), std::vector<std::string>{}) << "written to the working directory";
  expectNothingNewAtRoot();

  // The library refuses it as well (the CLI's check is not the only guard).
  hs::RunSpec opt;
  opt.poses_path = hs_test::dataFile("gestures.csv");
  opt.out_dir = "";
  opt.backend = hs::Backend::kTbb;
  opt.quiet = true;
  const std::string message = hs_test::errorOf([&] { hs::runGenerate(opt, nullptr); });
  EXPECT_NE(message.find("empty"), std::string::npos) << message;
  expectNothingNewAtRoot();
}

// ---------------------------------------------------------------------------------------------
// 5. AppendFile under a file size limit.

TEST(Durability, AppendFileCutsBackAPartialRecord) {
  TempDir tmp;
  const std::string path = tmp / "records.bin";
  const std::string result = inChild([&]() -> std::string {
    const size_t limit = 10000;
    limitFileSize(limit);
    hs::AppendFile file(path);
    std::string expected; // the appends that returned
    bool failed = false;
    for (int i = 0; i < 1000 && !failed; ++i) {
      // Record sizes 101..300, chosen so that no prefix sum lands exactly on the limit: the
      // failing record straddles it (the kernel writes part of it before EFBIG).
      std::string rec(size_t(101 + (i * 37) % 200), char('a' + i % 26));
      try {
        file.append(rec);
        expected += rec;
      } catch (const hs::Error& e) {
        failed = true;
        if (std::string(e.what()).find(path) == std::string::npos)
          return std::string("message does not name the file: ") + e.what();
        if (expected.size() + rec.size() <= limit) return "append failed below the limit";
      }
    }
    if (!failed) return "no append failed";
    if (expected.size() >= limit) return "test setup: the last good append reached the limit";
    if (file.size() != expected.size())
      return "size() " + std::to_string(file.size()) + " != " + std::to_string(expected.size());
    if (fs::file_size(path) != expected.size())
      return "file holds " + std::to_string(fs::file_size(path)) + " bytes, the appends that " +
             "returned " + std::to_string(expected.size()) + ": a partial record remains";
    if (readBytes(path) != expected) return "file contents differ from the appends that returned";

    // The file goes on from the last complete record: a record that fits is appended whole.
    const std::string tail(limit - expected.size(), 'z');
    file.append(tail);
    expected += tail;
    if (readBytes(path) != expected) return "append after a failed one is misplaced";
    // Rewrites within the file work; past the end they throw.
    file.writeAt(0, "HDR", 3);
    expected.replace(0, 3, "HDR");
    std::string why =
        throwsNaming("writeAt past the end", path, [&] { file.writeAt(limit, "x", 1); });
    if (!why.empty()) return why;
    // A record larger than the whole limit fails and leaves the file as it was.
    why = throwsNaming("append past the limit", path, [&] { file.append(std::string(64, 'q')); });
    if (!why.empty()) return why;
    file.close();
    if (readBytes(path) != expected) return "file changed by a failed append at the limit";

    // A fresh file whose first record is larger than the limit ends empty.
    const std::string path2 = path + ".2";
    hs::AppendFile second(path2);
    why = throwsNaming("first append past the limit", path2,
                       [&] { second.append(std::string(limit + 500, 'w')); });
    if (!why.empty()) return why;
    if (fs::file_size(path2) != 0 || second.size() != 0) return "partial first record remains";
    return "";
  });
  EXPECT_EQ(result, "");
}

} // namespace
