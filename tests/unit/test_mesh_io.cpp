#include "host/io/mesh_io.h"
#include "tests/test_support.h"

#include "host/util/error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace {

// Octahedron scaled by an awkward factor so positions are not round numbers; the normals of
// its vertices are the unit axes.
struct TestMesh {
  std::vector<float> positions, normals;
  std::vector<uint8_t> part_ids;
  std::vector<uint32_t> indices;

  hs::MeshView view() const {
    return {positions.data(), normals.data(), part_ids.data(),
            part_ids.size(),  indices.data(), indices.size() / 3};
  }
};

TestMesh makeOctahedron() {
  TestMesh mesh;
  const float kScale = 12.3456789f;
  // +x -x +y -y +z -z
  const float axes[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int i = 0; i < 6; ++i) {
    for (int k = 0; k < 3; ++k) {
      mesh.positions.push_back(axes[i][k] * kScale);
      mesh.normals.push_back(axes[i][k]);
    }
    mesh.part_ids.push_back(static_cast<uint8_t>(i * 40 + 3)); // up to 203: uchar, not char
  }
  // Counter-clockwise seen from outside.
  mesh.indices = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
  return mesh;
}

// Random finite floats over many magnitudes (denormals, -0, huge) to stress text round trips.
TestMesh makeAwkwardMesh(size_t vertex_count) {
  TestMesh mesh;
  std::mt19937 rng(1234);
  auto randomFloat = [&]() {
    for (;;) {
      uint32_t bits = static_cast<uint32_t>(rng());
      float value;
      std::memcpy(&value, &bits, sizeof(value));
      if (std::isfinite(value)) return value;
    }
  };
  for (size_t i = 0; i < vertex_count; ++i) {
    for (int k = 0; k < 3; ++k) {
      mesh.positions.push_back(randomFloat());
      mesh.normals.push_back(randomFloat());
    }
    mesh.part_ids.push_back(static_cast<uint8_t>(i));
  }
  mesh.positions[0] = -0.0f;
  mesh.positions[1] = std::numeric_limits<float>::denorm_min();
  mesh.positions[2] = std::numeric_limits<float>::max();
  mesh.normals[0] = 0.1f;
  mesh.normals[1] = -std::numeric_limits<float>::min();
  mesh.normals[2] = 16777217.0f;
  for (size_t t = 0; t + 2 < vertex_count; ++t)
    mesh.indices.insert(mesh.indices.end(), {uint32_t(t), uint32_t(t + 2), uint32_t(t + 1)});
  return mesh;
}

std::vector<uint32_t> floatBits(const std::vector<float>& values) {
  std::vector<uint32_t> bits(values.size());
  if (!values.empty()) std::memcpy(bits.data(), values.data(), values.size() * sizeof(float));
  return bits;
}

class MeshIo : public hs_test::FileTest {};

void expectSameMesh(const TestMesh& expected, const hs::MeshData& actual, bool with_parts) {
  EXPECT_EQ(floatBits(actual.positions), floatBits(expected.positions));
  EXPECT_EQ(floatBits(actual.normals), floatBits(expected.normals));
  EXPECT_EQ(actual.indices, expected.indices);
  if (with_parts)
    EXPECT_EQ(actual.part_ids, expected.part_ids);
  else
    EXPECT_TRUE(actual.part_ids.empty());
}

TEST_F(MeshIo, OctahedronIsClosedAndOutwardFacing) {
  // Sanity of the fixture itself: every face normal points away from the centre.
  TestMesh mesh = makeOctahedron();
  for (size_t t = 0; t < mesh.indices.size(); t += 3) {
    const float* a = &mesh.positions[3 * mesh.indices[t]];
    const float* b = &mesh.positions[3 * mesh.indices[t + 1]];
    const float* c = &mesh.positions[3 * mesh.indices[t + 2]];
    float u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    float v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    float n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    EXPECT_GT(n[0] * (a[0] + b[0] + c[0]) + n[1] * (a[1] + b[1] + c[1]) +
                  n[2] * (a[2] + b[2] + c[2]),
              0.0f)
        << "face " << t / 3;
  }
}

TEST_F(MeshIo, PlyRoundTripIsBitIdentical) {
  TestMesh mesh = makeOctahedron();
  std::string file = path("octa.ply");
  hs::writePly(file, mesh.view());
  expectSameMesh(mesh, hs::readPly(file), true);

  std::string bytes = slurp(file);
  const std::string kStart = "ply\nformat binary_little_endian 1.0\n";
  ASSERT_EQ(bytes.compare(0, kStart.size(), kStart), 0);
  size_t end = bytes.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  std::string header = bytes.substr(0, end + 11);
  EXPECT_NE(header.find("\ncomment handsynth mesh\n"), std::string::npos);
  EXPECT_NE(header.find("\nelement vertex 6\n"), std::string::npos);
  EXPECT_NE(header.find("\nelement face 8\n"), std::string::npos);
  EXPECT_NE(header.find("\nproperty uchar part\n"), std::string::npos);
  EXPECT_NE(header.find("\nproperty list uchar int vertex_indices\n"), std::string::npos);
  EXPECT_EQ(bytes.size(), header.size() + 6 * 25 + 8 * 13);
}

TEST_F(MeshIo, PlyRoundTripAwkwardFloats) {
  TestMesh mesh = makeAwkwardMesh(300);
  std::string file = path("awkward.ply");
  hs::writePly(file, mesh.view());
  expectSameMesh(mesh, hs::readPly(file), true);
}

TEST_F(MeshIo, PlyEmptyMesh) {
  TestMesh mesh;
  std::string file = path("empty.ply");
  hs::writePly(file, mesh.view());
  hs::MeshData read = hs::readPly(file);
  EXPECT_TRUE(read.positions.empty());
  EXPECT_TRUE(read.indices.empty());
}

TEST_F(MeshIo, ObjRoundTripIsBitIdentical) {
  TestMesh mesh = makeOctahedron();
  std::string file = path("octa.obj");
  hs::writeObj(file, mesh.view());
  expectSameMesh(mesh, hs::readObj(file), false);
  std::string text = slurp(file);
  EXPECT_NE(text.find("\nf 1//1 3//3 5//5\n"), std::string::npos) << text;
}

TEST_F(MeshIo, ObjRoundTripAwkwardFloats) {
  TestMesh mesh = makeAwkwardMesh(300);
  std::string file = path("awkward.obj");
  hs::writeObj(file, mesh.view());
  expectSameMesh(mesh, hs::readObj(file), false);
}

TEST_F(MeshIo, ObjAcceptsOtherFaceForms) {
  std::string file = path("forms.obj");
  spit(file, "# made by hand\r\n"
             "o thing\r\n"
             "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\n"
             "vt 0 0\r\n"
             "vn 0 0 1\r\nvn 0 0 1\r\nvn 0 0 1\r\n"
             "\r\n"
             "f 1/1/1 2//2 -1/1/-1\r\n");
  hs::MeshData mesh = hs::readObj(file);
  EXPECT_EQ(mesh.positions, (std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0}));
  EXPECT_EQ(mesh.normals, (std::vector<float>{0, 0, 1, 0, 0, 1, 0, 0, 1}));
  EXPECT_EQ(mesh.indices, (std::vector<uint32_t>{0, 1, 2}));
}

TEST_F(MeshIo, ObjErrorsNameFileAndLine) {
  std::string file = path("bad.obj");
  const std::string kHead = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvn 0 0 1\nvn 0 0 1\n";
  spit(file, "v 0 0 0\nv 1 0 x\n");
  expectError([&] { hs::readObj(file); }, file, "line 2");
  spit(file, kHead + "f 1//1 2//2 4//4\n");
  expectError([&] { hs::readObj(file); }, file, "line 7");
  spit(file, kHead + "f 1//2 2//2 3//3\n");
  expectError([&] { hs::readObj(file); }, file, "line 7");
  spit(file, kHead + "f 1 2 3\n");
  expectError([&] { hs::readObj(file); }, file, "line 7");
  spit(file, kHead + "f 1//1 2//2 3//3 1//1\n");
  expectError([&] { hs::readObj(file); }, file, "line 7");
  spit(file, kHead + "frobnicate\n");
  expectError([&] { hs::readObj(file); }, file, "line 7");
  spit(file, "v 0 0 0\n");
  expectError([&] { hs::readObj(file); }, file, "normals");
}

TEST_F(MeshIo, PlyCorruptInputsThrowNamingTheFile) {
  TestMesh mesh = makeOctahedron();
  std::string file = path("octa.ply");
  hs::writePly(file, mesh.view());
  std::string good = slurp(file);

  std::string bad = path("bad.ply");
  spit(bad, good.substr(0, good.size() - 1));
  expectError([&] { hs::readPly(bad); }, bad, "truncated");
  spit(bad, good + '\0');
  expectError([&] { hs::readPly(bad); }, bad, "trailing");
  spit(bad, good.substr(0, 40));
  expectError([&] { hs::readPly(bad); }, bad);
  spit(bad, "PLY\n" + good.substr(4));
  expectError([&] { hs::readPly(bad); }, bad, "magic");

  std::string ascii = good;
  ascii.replace(ascii.find("binary_little_endian"), 20, "ascii");
  spit(bad, ascii);
  expectError([&] { hs::readPly(bad); }, bad, "format");

  std::string reordered = good;
  size_t x = reordered.find("property float x\n");
  reordered.replace(x, 34, "property float y\nproperty float x\n");
  spit(bad, reordered);
  expectError([&] { hs::readPly(bad); }, bad);

  // Last face's last index set out of range.
  std::string out_of_range = good;
  int32_t index = 6;
  std::memcpy(&out_of_range[out_of_range.size() - 4], &index, sizeof(index));
  spit(bad, out_of_range);
  expectError([&] { hs::readPly(bad); }, bad, "out of range");

  std::string quad = good;
  quad[quad.size() - 13] = 4;
  spit(bad, quad);
  expectError([&] { hs::readPly(bad); }, bad, "triangles");
}

TEST_F(MeshIo, ReadersNameMissingFiles) {
  std::string missing = path("missing.file");
  expectError([&] { hs::readPly(missing); }, missing);
  expectError([&] { hs::readObj(missing); }, missing);
}

} // namespace
