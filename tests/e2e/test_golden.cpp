// Golden outputs: every file `generate` writes for a few small batches with all outputs on,
// against SHA-256 hashes taken with `sha256sum` (first taken before the host was rebuilt around the
// pipeline). A change that must not alter outputs keeps these; a change that alters them on purpose
// (the surface) regenerates tests/golden/ with tests/golden/make_golden.sh and says so. The
// manifest is the exception: it is kept whole (tests/golden/<case>.manifest.jsonl) and its numbers
// are compared to a tolerance, the rest of its text exactly. dataset.json (the run record, which
// names the pose file by its path) is only required to be there. Its keypoints differ in their last
// float bits between builds for different CPUs (-march=native; seen between an AVX-512 and an AVX2
// machine, and between -march=native and -march=x86-64 on one machine) while every mesh, map and
// image stays bit for bit the same.
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

using hs_test::TempDir;

// "hash  relative/path" lines (sha256sum's format) -> {path: hash}.
std::map<std::string, std::string> readHashList(const std::string& path) {
  std::map<std::string, std::string> out;
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    std::string hash = line.substr(0, 64), rel = line.substr(66);
    out[rel] = hash;
  }
  return out;
}

std::map<std::string, std::string> hashTree(const std::string& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file())
      out[fs::relative(e.path(), root).string()] =
          hs_test::sha256Hex(hs_test::readBytes(e.path().string()));
  return out;
}

// The first `rows` data rows of data/poses.csv (the cases use a small, fixed batch).
std::string posesHead(const TempDir& dir, size_t rows) {
  std::ifstream in(hs_test::dataFile("poses.csv"));
  std::ofstream out(dir / "head.csv");
  std::string line;
  for (size_t i = 0; i <= rows && std::getline(in, line); ++i) out << line << '\n';
  return dir / "head.csv";
}

// The numbers of a manifest line and the text between them.
struct Tokens {
  std::vector<std::string> text; // text.size() == numbers.size() + 1
  std::vector<double> numbers;
};
Tokens tokenize(const std::string& line) {
  Tokens t;
  std::string cur;
  for (size_t i = 0; i < line.size();) {
    const char c = line[i];
    const bool starts_number =
        (c == '-' || (c >= '0' && c <= '9')) && (i == 0 || std::strchr("[:,", line[i - 1]));
    if (starts_number) {
      char* end = nullptr;
      const double v = std::strtod(line.c_str() + i, &end);
      t.text.push_back(cur);
      cur.clear();
      t.numbers.push_back(v);
      i = size_t(end - line.c_str());
    } else {
      cur += c;
      ++i;
    }
  }
  t.text.push_back(cur);
  return t;
}

// Two manifests: the same lines, the same text, numbers within 1e-4 (absolute, for values up
// to about 1) or 1e-6 relative: keypoints in mm and pixels, 2 to 3 orders above float's last
// bits, far below anything a change of the model or the pipeline would move.
void expectSameManifest(const std::string& name, const std::string& expected_text,
                        const std::string& actual_text) {
  std::istringstream e(expected_text), a(actual_text);
  std::string le, la;
  size_t line = 0, worse = 0;
  double worst = 0;
  while (true) {
    const bool ge = bool(std::getline(e, le)), ga = bool(std::getline(a, la));
    if (!ge || !ga) {
      EXPECT_EQ(ge, ga) << name << ": manifest line counts differ at line " << line;
      break;
    }
    ++line;
    const Tokens te = tokenize(le), ta = tokenize(la);
    if (te.text != ta.text) {
      ADD_FAILURE() << name << ": manifest line " << line << " differs beyond its numbers";
      continue;
    }
    for (size_t k = 0; k < te.numbers.size(); ++k) {
      const double d = std::fabs(te.numbers[k] - ta.numbers[k]);
      worst = std::max(worst, d);
      if (d > std::max(1e-4, 1e-6 * std::fabs(te.numbers[k])) && worse++ < 5)
        ADD_FAILURE() << name << ": manifest line " << line << " number " << k << ": "
                      << te.numbers[k] << " expected, " << ta.numbers[k] << " written";
    }
  }
  std::printf("  %s: manifest numbers within %.3g of the golden ones\n", name.c_str(), worst);
}

// Runs one case and compares every written file with tests/golden/<name>.sha256, and the
// manifest with tests/golden/<name>.manifest.jsonl.
void checkCase(const std::string& name, const std::string& args) {
  TempDir dir;
  const std::string head = posesHead(dir, 30);
  std::string full = args;
  for (size_t p; (p = full.find("@HEAD")) != std::string::npos;) full.replace(p, 5, head);
  for (size_t p; (p = full.find("@DATA")) != std::string::npos;)
    full.replace(p, 5, std::string(HANDSYNTH_SOURCE_DIR) + "/data");
  hs_test::CliRun r = hs_test::runCli(full + " --out " + dir.file("out") + " --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto expected =
      readHashList(std::string(HANDSYNTH_SOURCE_DIR) + "/tests/golden/" + name + ".sha256");
  const auto actual = hashTree(dir.file("out"));
  ASSERT_FALSE(expected.empty());
  for (const auto& [rel, hash] : expected) {
    auto it = actual.find(rel);
    if (it == actual.end())
      ADD_FAILURE() << name << ": missing " << rel;
    else
      EXPECT_EQ(it->second, hash) << name << ": " << rel << " differs";
  }
  for (const auto& [rel, hash] : actual)
    // Not hashed: the manifest (compared to a tolerance below), the records (they name the pose
    // file's path) and the lock (empty after the run).
    EXPECT_TRUE(expected.count(rel) || rel == "manifest.jsonl" || rel == "dataset.json" ||
                rel == "run.json" || rel == ".handsynth.lock")
        << name << ": unexpected file " << rel;
  const std::string golden_manifest =
      std::string(HANDSYNTH_SOURCE_DIR) + "/tests/golden/" + name + ".manifest.jsonl";
  ASSERT_TRUE(actual.count("manifest.jsonl")) << name << ": no manifest";
  EXPECT_TRUE(actual.count("dataset.json")) << name << ": no run record";
  expectSameManifest(name, hs_test::readBytes(golden_manifest),
                     hs_test::readBytes(dir.file("out/manifest.jsonl")));
}

} // namespace

// The command lines below are the ones tests/golden/make_golden.sh runs.
TEST(Golden, PlyMapsAllCamerasPreviewControlNetsGeometryImage) {
  checkCase("ply_all", "generate --backend tbb --poses @DATA/gestures.csv --tess 4 --size 64x48 "
                       "--camera all --preview --controlnets --geometry-image --mesh ply");
}

TEST(Golden, BatchedNpyTwoCamerasRleFloatNormalsSmallChunks) {
  checkCase("npy_rle",
            "generate --backend tbb --poses @HEAD --tess 5 --mesh npy --camera palm,tips "
            "--size 48x40 --exr-compression rle --float-normals --chunk 7");
}

TEST(Golden, ObjNoMapsPreviewOnly) {
  checkCase("obj_preview", "generate --backend tbb --poses @HEAD --tess 3 --mesh obj --maps none "
                           "--preview --size 40x40 --profile paper --chunk 4");
}
