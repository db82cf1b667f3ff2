// Golden outputs: every file `generate` writes for a few small batches with all outputs on,
// against SHA-256 hashes taken with `sha256sum` before the host redesign (issue 8). A change
// that must not alter outputs keeps these; a change that alters them on purpose (the surface)
// regenerates tests/golden/*.sha256 with tests/golden/make_golden.sh and says so.
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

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

// Runs one case and compares every written file with tests/golden/<name>.sha256.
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
    EXPECT_TRUE(expected.count(rel)) << name << ": unexpected file " << rel;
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
