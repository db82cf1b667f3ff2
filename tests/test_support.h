// Shared helpers for the tests (all inline: tests/*.cpp are linked into one binary).
#pragma once

#include "host/error.h"
#include "host/profile.h"

#include <gtest/gtest.h>

#include <cmath>

#include <algorithm>
#include <filesystem>
#include <fstream>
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

inline const hs::HandProfile& defaultProfile() {
  static const hs::HandProfile profile = hs::loadProfile("default");
  return profile;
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
