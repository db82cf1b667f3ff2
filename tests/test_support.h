// Shared helpers for the tests (all inline: tests/unit/*.cpp and tests/e2e/*.cpp are linked
// into one binary).
#pragma once

#include "host/eval/cl_evaluator.h"
#include "host/eval/evaluator_factory.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/poses/pose_source.h"
#include "host/util/error.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include <stdlib.h>

namespace hs_test {

// A fresh directory under /tmp, removed (with everything in it) by the destructor.
class TempDir {
public:
  TempDir() {
    char templ[] = "/tmp/hs_test_XXXXXX";
    const char* made = mkdtemp(templ);
    if (!made) throw std::runtime_error("mkdtemp failed");
    path_ = made;
  }
  ~TempDir() {
    namespace fs = std::filesystem;
    std::error_code ec;
    // A test may have made the directory read-only; give it back so it can be removed.
    fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  std::string operator/(const std::string& name) const { return file(name); }

  // Names in the directory, sorted (to spot leftover temporaries).
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(path_))
      names.push_back(e.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }

private:
  std::string path_;
};

// How long a test waits for a child process to reach a point (not a speed assertion: a
// deadline after which the test gives up). Sanitizer builds run several times slower, so
// .ci/run scales the waits with HANDSYNTH_TEST_TIME_SCALE (default 1).
inline std::chrono::steady_clock::duration waitLimit(int seconds) {
  double scale = 1.0;
  if (const char* text = std::getenv("HANDSYNTH_TEST_TIME_SCALE")) {
    char* end = nullptr;
    const double v = std::strtod(text, &end);
    if (end != text && *end == '\0' && v >= 1.0 && v <= 100.0) scale = v;
  }
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(seconds * scale));
}

// The records of <dir>/manifest.jsonl, one per line (every line must be complete JSON).
inline std::vector<nlohmann::json> readManifestRecords(const std::string& dir) {
  std::vector<nlohmann::json> out;
  std::ifstream in(dir + "/manifest.jsonl", std::ios::binary);
  for (std::string line; std::getline(in, line);) out.push_back(nlohmann::json::parse(line));
  return out;
}

// Writes `bytes` to `path` (binary), failing the test if that does not work.
inline void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  ASSERT_TRUE(out.good()) << path;
}

// The whole file, "" if it cannot be read.
inline std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The complete (newline-terminated) lines of a file a run may be appending to; 0 if it does
// not exist. What polls a running program's manifest counts these (a record being written is
// not yet a line).
inline size_t manifestLines(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return 0;
  const std::string text = readBytes(path);
  return size_t(std::count(text.begin(), text.end(), '\n'));
}

// The message of the hs::Error that `fn` throws ("" and a test failure if none).
template <class Fn> std::string errorOf(Fn&& fn) {
  try {
    fn();
  } catch (const hs::Error& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected hs::Error";
  return "";
}

// Index of the first float whose bits differ, or -1 when the arrays are bit-identical.
inline long firstBitDifference(const float* a, const float* b, size_t n) {
  for (size_t i = 0; i < n; ++i)
    if (std::memcmp(a + i, b + i, sizeof(float)) != 0) return long(i);
  return -1;
}

inline long firstBitDifference(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() != b.size()) return 0;
  return firstBitDifference(a.data(), b.data(), a.size());
}

// HANDSYNTH_REQUIRE_OPENCL=1 (.ci/run sets it): a missing OpenCL device is a failure, not a skip.
inline bool requireOpenCl() {
  const char* env = std::getenv("HANDSYNTH_REQUIRE_OPENCL");
  return env && std::string(env) == "1";
}

// This build has OpenCL and sees a device.
inline bool openClUsable() {
  return hs::openClBuiltIn() && !hs::listClDevices().empty();
}

// The one skip of the OpenCL tests: without a device (or built without OpenCL) the test skips
// with a message, or fails under HANDSYNTH_REQUIRE_OPENCL=1. A macro: FAIL() and GTEST_SKIP()
// return from the test body.
#define SKIP_WITHOUT_OPENCL()                                                                      \
  do {                                                                                             \
    if (!hs_test::openClUsable()) {                                                                \
      if (hs_test::requireOpenCl()) FAIL() << "no OpenCL device, but HANDSYNTH_REQUIRE_OPENCL=1";  \
      GTEST_SKIP() << "no OpenCL device (install pocl-opencl-icd) or built without OpenCL; "       \
                      "OpenCL test skipped";                                                       \
    }                                                                                              \
  } while (0)

inline const hs::HandProfile& defaultProfile() {
  static const hs::HandProfile profile = hs::loadProfile("default");
  return profile;
}

// The default profile's topology at tessellation `tess`.
inline hs::Topology defaultTopology(int tess) {
  return hs::buildTopology(tess, defaultProfile().rig);
}

// Double-precision 3-vector for test-side reference computations (found by ADL).
struct D3 {
  double x = 0, y = 0, z = 0;
};
inline D3 operator+(D3 a, D3 b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
inline D3 operator-(D3 a, D3 b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
inline D3 operator*(double s, D3 a) {
  return {s * a.x, s * a.y, s * a.z};
}
inline double dot(D3 a, D3 b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline D3 cross(D3 a, D3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double norm(D3 a) {
  return std::sqrt(dot(a, a));
}
inline double dist(D3 a, D3 b) {
  return norm(a - b);
}

// The depth (camera z) at which the ray from the camera centre through pixel (u, v) of a pinhole
// (fx, fy, cx, cy) meets triangle abc (camera space), or +infinity (Moller-Trumbore; the ray's
// direction has z = 1, so its parameter is the depth).
inline double rayDepth(double u, double v, double fx, double fy, double cx, double cy, D3 a, D3 b,
                       D3 c) {
  const D3 d = {(u - cx) / fx, (v - cy) / fy, 1.0};
  const D3 e1 = b - a, e2 = c - a, pv = cross(d, e2);
  const double det = dot(e1, pv);
  if (std::fabs(det) < 1e-12) return INFINITY;
  const D3 tv = D3{0, 0, 0} - a;
  const double s = dot(tv, pv) / det;
  if (s < 0 || s > 1) return INFINITY;
  const D3 qv = cross(tv, e1);
  const double t = dot(d, qv) / det;
  if (t < 0 || s + t > 1) return INFINITY;
  const double w = dot(e2, qv) / det;
  return w > 0 ? w : INFINITY;
}
inline D3 unit(D3 a) {
  return (1.0 / norm(a)) * a;
}
inline std::string str(D3 a) {
  std::ostringstream o;
  o.precision(9);
  o << "(" << a.x << ", " << a.y << ", " << a.z << ")";
  return o.str();
}

} // namespace hs_test

namespace hs_test {

// SHA-256 (FIPS 180-4) of a byte string, as 64 lowercase hex digits. For golden-output tests:
// an independent check of bytes the program writes (compare with `sha256sum`).
inline std::string sha256Hex(const std::string& bytes) {
  static const uint32_t k[64] = {
      0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4,
      0xab1c5ed5, 0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe,
      0x9bdc06a7, 0xc19bf174, 0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f,
      0x4a7484aa, 0x5cb0a9dc, 0x76f988da, 0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7,
      0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967, 0x27b70a85, 0x2e1b2138, 0x4d2c6dfc,
      0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85, 0xa2bfe8a1, 0xa81a664b,
      0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070, 0x19a4c116,
      0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
      0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7,
      0xc67178f2};
  uint32_t h[8] = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                   0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  std::string msg = bytes;
  const uint64_t bits = uint64_t(bytes.size()) * 8;
  msg += char(0x80);
  while (msg.size() % 64 != 56) msg += char(0);
  for (int i = 7; i >= 0; --i) msg += char((bits >> (i * 8)) & 0xff);
  auto rotr = [](uint32_t x, int n) { return (x >> n) | (x << (32 - n)); };
  for (size_t block = 0; block < msg.size(); block += 64) {
    uint32_t w[64];
    for (int t = 0; t < 16; ++t) {
      const unsigned char* p = reinterpret_cast<const unsigned char*>(msg.data() + block + 4 * t);
      w[t] = uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | uint32_t(p[3]);
    }
    for (int t = 16; t < 64; ++t) {
      uint32_t s0 = rotr(w[t - 15], 7) ^ rotr(w[t - 15], 18) ^ (w[t - 15] >> 3);
      uint32_t s1 = rotr(w[t - 2], 17) ^ rotr(w[t - 2], 19) ^ (w[t - 2] >> 10);
      w[t] = w[t - 16] + s0 + w[t - 7] + s1;
    }
    uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], hh = h[7];
    for (int t = 0; t < 64; ++t) {
      uint32_t t1 =
          hh + (rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25)) + ((e & f) ^ (~e & g)) + k[t] + w[t];
      uint32_t t2 = (rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
      hh = g;
      g = f;
      f = e;
      e = d + t1;
      d = c;
      c = b;
      b = a;
      a = t1 + t2;
    }
    uint32_t add[8] = {a, b, c, d, e, f, g, hh};
    for (int i = 0; i < 8; ++i) h[i] += add[i];
  }
  std::string hex;
  const char* digits = "0123456789abcdef";
  for (uint32_t v : h)
    for (int i = 28; i >= 0; i -= 4) hex += digits[(v >> i) & 0xf];
  return hex;
}

// Result of running the handsynth binary.
struct CliRun {
  int status;         // exit status, -1 if it did not exit normally
  std::string output; // stdout + stderr
};

// Runs the binary (HANDSYNTH_CLI) with `args`; `env` ("NAME=value " pairs) goes in front.
inline CliRun runCli(const std::string& args, const std::string& env = "") {
  std::string cmd = env + std::string(HANDSYNTH_CLI) + " " + args + " 2>&1";
  CliRun r{0, {}};
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return {-1, "popen failed"};
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) r.output.append(buf, n);
  int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

// Starts argv[0] (a path) with `argv`, stdout and stderr to `log`, in `cwd` if not empty.
inline pid_t spawn(const std::vector<std::string>& argv, const std::string& log,
                   const std::string& cwd = "") {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = ::fork();
  if (pid == 0) {
    // Only async-signal-safe calls between fork and exec.
    if (!cwd.empty() && ::chdir(cwd.c_str()) != 0) ::_exit(126);
    int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (fd < 0) ::_exit(126);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::close(fd);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  return pid;
}

struct Exit {
  bool exited = false;
  int status = -1; // exit status if exited
  int signal = 0;  // terminating signal if killed
};

inline Exit waitFor(pid_t pid) {
  int raw = 0;
  while (::waitpid(pid, &raw, 0) < 0 && errno == EINTR) {
  }
  Exit e;
  if (WIFEXITED(raw)) e.exited = true, e.status = WEXITSTATUS(raw);
  if (WIFSIGNALED(raw)) e.signal = WTERMSIG(raw);
  return e;
}

// Every regular file under root (hidden ones too), relative path -> bytes.
inline std::map<std::string, std::string> tree(const std::string& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root))
    if (e.is_regular_file())
      out[std::filesystem::relative(e.path(), root).string()] = readBytes(e.path().string());
  return out;
}

// Names where two trees differ (missing on either side, or other bytes); "" when equal.
inline std::string treeDifference(const std::string& a, const std::string& b) {
  const auto ta = tree(a), tb = tree(b);
  std::string diff;
  for (const auto& [rel, bytes] : ta) {
    auto it = tb.find(rel);
    if (it == tb.end())
      diff += "only in " + a + ": " + rel + "\n";
    else if (it->second != bytes)
      diff += "differs: " + rel + "\n";
  }
  for (const auto& [rel, bytes] : tb)
    if (!ta.count(rel)) diff += "only in " + b + ": " + rel + "\n";
  return diff;
}

// Path of a bundled data file.
inline std::string dataFile(const std::string& name) {
  return std::string(HANDSYNTH_SOURCE_DIR) + "/data/" + name;
}

// Expects `fn` to throw hs::Error whose message names `file` (and contains `what`).
template <class Fn>
void expectErrorNaming(Fn fn, const std::string& file, const std::string& what = "") {
  try {
    fn();
    ADD_FAILURE() << "no hs::Error for " << file;
  } catch (const hs::Error& e) {
    std::string message = e.what();
    EXPECT_NE(message.find(file), std::string::npos) << message;
    EXPECT_NE(message.find(what), std::string::npos) << message;
  }
}

// A fixture for file reader/writer tests: a fresh directory, byte I/O, error expectations.
class FileTest : public ::testing::Test {
protected:
  std::string path(const std::string& name) const { return tmp_.file(name); }

  static std::string slurp(const std::string& file) { return readBytes(file); }
  static void spit(const std::string& file, const std::string& contents) {
    writeBytes(file, contents);
  }
  template <class Fn>
  static void expectError(Fn fn, const std::string& file, const std::string& what = "") {
    expectErrorNaming(fn, file, what);
  }

  TempDir tmp_;
  const std::string& dir_ = tmp_.path();
};

// Reads a pose source to its end in chunks of `chunk`, checking each chunk's size (`expected`
// poses in all) and nextIndex (from `first`) as it goes, and that the end stays the end.
inline hs::PoseBatch readAllChunks(hs::PoseSource& source, size_t chunk, size_t first,
                                   size_t expected) {
  hs::PoseBatch all, part;
  EXPECT_EQ(source.nextIndex(), first);
  for (;;) {
    source.next(part, chunk);
    EXPECT_EQ(part.count, std::min(chunk, expected - std::min(expected, all.count)));
    EXPECT_EQ(part.values.size(), part.count * hs::kNumDofs);
    EXPECT_EQ(part.ids.size(), part.count);
    if (part.count == 0) break;
    all.values.insert(all.values.end(), part.values.begin(), part.values.end());
    all.ids.insert(all.ids.end(), part.ids.begin(), part.ids.end());
    all.count += part.count;
    EXPECT_EQ(source.nextIndex(), first + all.count);
    if (all.count > expected) break; // runaway guard
  }
  source.next(part, chunk); // the end stays the end
  EXPECT_EQ(part.count, 0u);
  EXPECT_EQ(source.nextIndex(), first + all.count);
  return all;
}

} // namespace hs_test
