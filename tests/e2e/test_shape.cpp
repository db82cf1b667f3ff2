// Hand shapes (host/model/shape.h): a shaped hand is the profile's rig with its sizes
// scaled. Checked against closed forms on the posed rest hand: a global scale scales every
// vertex and joint about the wrist; a finger's length factor scales that finger's bone lengths
// and nothing else; a breadth factor its cross-sections; the palm breadth the knuckles' spread
// in x. Then the paths in: CSV columns and (N, 38) .npy rows give the same hands, out-of-range
// factors are errors naming row and column, the sampler's shapes are reproducible and follow
// the documented spread, and `generate` records the shape and meshes that shaped rig.
#include "host/eval/posed_mesh.h"
#include "host/model/layout.h"
#include "host/model/shape.h"
#include "host/poses/sampler.h"
#include "host/util/npy.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

namespace {

using hs_test::TempDir;

const hs::HandProfile& prof() {
  return hs_test::defaultProfile();
}

std::array<float, hs::kShapeDims> shapeWith(int factor, float value) {
  std::array<float, hs::kShapeDims> s = hs::meanShape();
  s[size_t(factor)] = value;
  return s;
}

hs::PosedBatch restHand(const HsRig& rig, const hs::Topology& topo) {
  return hs::posedMesh(rig, topo, prof().rest.data());
}

double jointDistance(const hs::PosedBatch& b, int i, int j) {
  const float* p = b.jointsOf(0);
  return std::sqrt(std::pow(double(p[i * 3]) - p[j * 3], 2) +
                   std::pow(double(p[i * 3 + 1]) - p[j * 3 + 1], 2) +
                   std::pow(double(p[i * 3 + 2]) - p[j * 3 + 2], 2));
}

TEST(Shape, MeanShapeIsTheProfileRigBitForBit) {
  for (const char* name : {"default", "paper", "tubes"}) {
    const hs::HandProfile p = hs::loadProfile(name);
    const HsRig rig = hs::shapedRig(p, hs::meanShape().data());
    EXPECT_EQ(std::memcmp(&rig, &p.rig, sizeof(HsRig)), 0) << name;
  }
}

TEST(Shape, AnyShapeFactorOfOneRebuildsTheSameRig) {
  // Not the mean-shape shortcut: 1 + 0 for one factor and 1 for the rest still goes through
  // the rebuild when another factor differs; scaling by exactly 1 must change nothing, so a
  // shape differing only in one finger's length leaves every other chain's fields alone.
  const HsRig a = hs::shapedRig(prof(), shapeWith(hs::kShapeLength + 1, 1.1f).data());
  for (int c = 0; c < HS_NUM_CHAINS; ++c) {
    if (c == 1) continue;
    for (int b = 0; b < 3; ++b) EXPECT_EQ(a.length[c][b], prof().rig.length[c][b]);
    for (int b = 0; b < HS_BONES_PER_CHAIN; ++b) {
      EXPECT_EQ(a.half_width[c][b], prof().rig.half_width[c][b]);
      EXPECT_EQ(a.half_height[c][b], prof().rig.half_height[c][b]);
    }
  }
  for (int b = 0; b < 3; ++b) EXPECT_FLOAT_EQ(a.length[1][b], prof().rig.length[1][b] * 1.1f);
}

TEST(Shape, GlobalScaleScalesEveryVertexAndJointAboutTheWrist) {
  const hs::Topology topo = hs_test::defaultTopology(6);
  const hs::PosedBatch mean = restHand(prof().rig, topo);
  for (float s : {0.85f, 1.15f}) {
    SCOPED_TRACE(s);
    const HsRig rig = hs::shapedRig(prof(), shapeWith(hs::kShapeScale, s).data());
    const hs::PosedBatch big = restHand(rig, topo);
    double worst = 0;
    for (size_t k = 0; k < topo.vertex_count * 3; ++k)
      worst = std::max(worst, std::fabs(double(big.positions[k]) - s * double(mean.positions[k])));
    EXPECT_LT(worst, 2e-3) << "mm"; // float rounding over a ~200 mm hand
    for (size_t k = 0; k < topo.vertex_count * 3; ++k)
      ASSERT_NEAR(big.normals[k], mean.normals[k], 1e-3) << k; // a scale keeps every normal
    for (size_t k = 0; k < hs::kJointFloatsPerPose; ++k)
      EXPECT_NEAR(big.joints[k], s * mean.joints[k], 1e-3);
  }
}

TEST(Shape, FingerLengthScalesThatFingersBonesOnly) {
  const hs::Topology topo = hs_test::defaultTopology(4);
  const hs::PosedBatch mean = restHand(prof().rig, topo);
  // mediapipe21 joints: index 5 (MCP) .. 8 (tip), middle 9 .. 12.
  const HsRig rig = hs::shapedRig(prof(), shapeWith(hs::kShapeLength + 1, 1.08f).data());
  const hs::PosedBatch longer = restHand(rig, topo);
  EXPECT_NEAR(jointDistance(longer, 5, 6), 1.08 * jointDistance(mean, 5, 6), 1e-3);
  EXPECT_NEAR(jointDistance(longer, 6, 7), 1.08 * jointDistance(mean, 6, 7), 1e-3);
  EXPECT_NEAR(jointDistance(longer, 7, 8), 1.08 * jointDistance(mean, 7, 8), 1e-3);
  for (int j = 0; j < HS_NUM_JOINTS; ++j) {
    if (j >= 6 && j <= 8) continue; // the index finger's PIP, DIP and tip moved
    for (int x = 0; x < 3; ++x)
      EXPECT_EQ(longer.joints[size_t(j * 3 + x)], mean.joints[size_t(j * 3 + x)]) << j;
  }
}

// Half-extent along `axis` (0: x, breadth; 1: y, thickness) of the vertices of part `part`
// whose z is within 1 mm of z0 (rest pose: fingers along -z).
double halfExtentAt(const hs::PosedBatch& b, const hs::Topology& topo, int part, double z0,
                    int axis) {
  double lo = 1e9, hi = -1e9;
  for (size_t v = 0; v < topo.vertex_count; ++v) {
    if (topo.part_ids[v] != part) continue;
    const float* p = b.positionsOf(0, topo) + v * 3;
    if (std::fabs(p[2] - z0) > 1.0) continue;
    lo = std::min(lo, double(p[axis])), hi = std::max(hi, double(p[axis]));
  }
  return 0.5 * (hi - lo);
}

TEST(Shape, FingerBreadthScalesItsSections) {
  // Beyond the web (the middle phalanx) every section of the finger scales by the factor, in
  // breadth and thickness; at the knuckle the ring's sides are shared with the palm's web
  // points, which sit between this finger and its unchanged neighbours.
  const hs::Topology topo = hs_test::defaultTopology(16);
  const std::vector<std::string>& parts = hs::partNames();
  const int middle_middle =
      int(std::find(parts.begin(), parts.end(), "middle_middle") - parts.begin());
  const hs::PosedBatch mean = restHand(prof().rig, topo);
  const HsRig rig = hs::shapedRig(prof(), shapeWith(hs::kShapeBreadth + 2, 1.1f).data());
  const hs::PosedBatch broad = restHand(rig, topo);
  // Mid-shaft of the middle finger's middle phalanx: PIP (joint 10) to DIP (joint 11).
  const double z0 = 0.5 * (double(mean.joints[10 * 3 + 2]) + mean.joints[11 * 3 + 2]);
  for (int axis : {0, 1}) {
    const double w0 = halfExtentAt(mean, topo, middle_middle, z0, axis);
    const double w1 = halfExtentAt(broad, topo, middle_middle, z0, axis);
    ASSERT_GT(w0, 5.0);
    EXPECT_NEAR(w1 / w0, 1.1, 0.002) << "axis " << axis;
  }
  // The rest of the hand does not move: the index finger's vertices are the same.
  const int index_middle =
      int(std::find(parts.begin(), parts.end(), "index_middle") - parts.begin());
  for (size_t v = 0; v < topo.vertex_count; ++v) {
    if (topo.part_ids[v] != index_middle) continue;
    for (int x = 0; x < 3; ++x)
      ASSERT_EQ(broad.positions[v * 3 + size_t(x)], mean.positions[v * 3 + size_t(x)]);
  }
}

TEST(Shape, PalmBreadthSpreadsTheKnucklesInX) {
  const hs::Topology topo = hs_test::defaultTopology(4);
  const hs::PosedBatch mean = restHand(prof().rig, topo);
  const HsRig rig = hs::shapedRig(prof(), shapeWith(hs::kShapePalmBreadth, 0.92f).data());
  const hs::PosedBatch narrow = restHand(rig, topo);
  // Index MCP (5) and little MCP (17) are the roots of their chains: x scales about x = 0.
  for (int j : {5, 9, 13, 17}) {
    EXPECT_NEAR(narrow.joints[size_t(j * 3)], 0.92 * mean.joints[size_t(j * 3)], 1e-3) << j;
    EXPECT_EQ(narrow.joints[size_t(j * 3 + 2)], mean.joints[size_t(j * 3 + 2)]) << j;
  }
}

TEST(Shape, SampledShapesAreReproducibleAndFollowTheSpread) {
  constexpr size_t n = 4000;
  std::vector<double> sum(hs::kShapeDims), sum2(hs::kShapeDims);
  for (size_t k = 0; k < n; ++k) {
    float a[hs::kShapeDims], b[hs::kShapeDims];
    hs::sampleShape(a, 42, k, 3000);
    hs::sampleShape(b, 42, k, 3000);
    ASSERT_EQ(std::memcmp(a, b, sizeof a), 0);
    for (int i = 0; i < hs::kShapeDims; ++i) {
      const double sd = hs::shapeTable()[size_t(i)].sd;
      ASSERT_LE(std::fabs(a[i] - 1.0), 2.5 * sd + 1e-6) << i; // truncated at 2.5 sd
      ASSERT_GE(a[i], hs::kShapeMin);
      ASSERT_LE(a[i], hs::kShapeMax);
      sum[size_t(i)] += a[i] - 1.0;
      sum2[size_t(i)] += (a[i] - 1.0) * (a[i] - 1.0);
    }
  }
  for (int i = 0; i < hs::kShapeDims; ++i) {
    const double sd = hs::shapeTable()[size_t(i)].sd;
    const double mean = sum[size_t(i)] / n, var = sum2[size_t(i)] / n - mean * mean;
    EXPECT_NEAR(mean, 0.0, 4 * sd / std::sqrt(double(n))) << i;
    // A normal truncated at +-2.5 sd has 0.9606 sd of spread.
    EXPECT_NEAR(std::sqrt(var) / sd, 0.9606, 0.05) << i;
  }
  float other[hs::kShapeDims], first[hs::kShapeDims];
  hs::sampleShape(first, 42, 0, 3000);
  hs::sampleShape(other, 43, 0, 3000);
  EXPECT_NE(std::memcmp(first, other, sizeof first), 0);
}

TEST(Shape, SamplerGivesOneShapePerSampleAndPerSequence) {
  hs::SamplerOptions o;
  o.mode = hs::SampleMode::kSequence;
  o.count = 20;
  o.frames = 10;
  o.seed = 5;
  o.max_penetration_mm = 0;
  o.shapes = hs::ShapeMode::kSample;
  const hs::PoseSampler s(prof(), o);
  float pose[hs::kNumDofs], a[hs::kShapeDims], b[hs::kShapeDims], c[hs::kShapeDims];
  s.draw(0, pose, a);
  s.draw(9, pose, b);
  s.draw(10, pose, c);
  EXPECT_EQ(std::memcmp(a, b, sizeof a), 0); // one hand through a sequence
  EXPECT_NE(std::memcmp(a, c, sizeof a), 0); // another for the next
  EXPECT_FALSE(hs::isMeanShape(a));
  o.shapes = hs::ShapeMode::kMean;
  const hs::PoseSampler mean(prof(), o);
  mean.draw(3, pose, a);
  EXPECT_TRUE(hs::isMeanShape(a));
}

TEST(Shape, CsvAndNpyShapesGiveTheShapedMeshAndAreRecorded) {
  TempDir dir;
  // Two poses: one with a few factors set (the rest default to 1), one without any.
  hs_test::writeBytes(dir / "p.csv", "id,index_pip_flex,shape_scale,shape_breadth_ring\n"
                                     "a,30,1.1,0.95\n"
                                     "b,10,1,1\n");
  hs_test::CliRun csv = hs_test::runCli("generate --poses " + dir / "p.csv" +
                                        " --mesh npy --maps none "
                                        "--backend tbb --quiet --out " +
                                        dir / "csv");
  ASSERT_EQ(csv.status, 0) << csv.output;
  // The same rows as (2, 38) float32 .npy.
  std::vector<float> rows(2 * (hs::kNumDofs + hs::kShapeDims));
  for (int r = 0; r < 2; ++r) {
    float* row = &rows[size_t(r) * (hs::kNumDofs + hs::kShapeDims)];
    std::copy(prof().rest.begin(), prof().rest.end(), row);
    row[hs::findDof("index_pip_flex")] = r == 0 ? 30.0f : 10.0f;
    for (int k = 0; k < hs::kShapeDims; ++k) row[hs::kNumDofs + k] = 1.0f;
    if (r == 0) {
      row[hs::kNumDofs + hs::kShapeScale] = 1.1f;
      row[hs::kNumDofs + hs::kShapeBreadth + 3] = 0.95f;
    }
  }
  std::string npy =
      hs::npyHeader(hs::NpyType::kFloat32, {2, size_t(hs::kNumDofs + hs::kShapeDims)});
  npy.append(reinterpret_cast<const char*>(rows.data()), rows.size() * sizeof(float));
  hs_test::writeBytes(dir / "p.npy", npy);
  hs_test::CliRun np = hs_test::runCli("generate --poses " + dir / "p.npy" +
                                       " --mesh npy --maps none "
                                       "--backend tbb --quiet --out " +
                                       dir / "npy");
  ASSERT_EQ(np.status, 0) << np.output;
  EXPECT_EQ(hs_test::readBytes(dir / "csv/vertices.npy"),
            hs_test::readBytes(dir / "npy/vertices.npy"));

  const std::vector<nlohmann::json> m = hs_test::readManifestRecords(dir / "csv");
  ASSERT_EQ(m.size(), 2u);
  EXPECT_FLOAT_EQ(m[0]["shape"]["scale"].get<float>(), 1.1f);
  EXPECT_FLOAT_EQ(m[0]["shape"]["breadth_ring"].get<float>(), 0.95f);
  EXPECT_FLOAT_EQ(m[0]["shape"]["length_index"].get<float>(), 1.0f);
  EXPECT_FLOAT_EQ(m[1]["shape"]["scale"].get<float>(), 1.0f);

  // The written vertices are the shaped rig's mesh (serial evaluator here, tbb there: the
  // same bits).
  const hs::NpyArray v = hs::readNpy(dir / "csv/vertices.npy");
  const float* vf = reinterpret_cast<const float*>(v.data.data());
  const hs::Topology topo = hs_test::defaultTopology(hs::kDefaultTess);
  std::array<float, hs::kShapeDims> shape = hs::meanShape();
  shape[hs::kShapeScale] = 1.1f;
  shape[hs::kShapeBreadth + 3] = 0.95f;
  std::vector<float> pose(prof().rest.begin(), prof().rest.end());
  pose[size_t(hs::findDof("index_pip_flex"))] = 30.0f;
  const hs::PosedBatch want = hs::posedMesh(hs::shapedRig(prof(), shape.data()), topo, pose.data());
  ASSERT_EQ(v.data.size(), 2 * topo.vertex_count * 3 * sizeof(float));
  EXPECT_EQ(std::memcmp(vf, want.positions.data(), want.positions.size() * 4), 0);

  // Without shape columns, no shape in the record (and the bytes of before).
  hs_test::writeBytes(dir / "q.csv", "id,index_pip_flex\nb,10\n");
  ASSERT_EQ(hs_test::runCli("generate --poses " + dir / "q.csv" +
                            " --mesh none --maps none --quiet --out " + dir / "plain")
                .status,
            0);
  EXPECT_FALSE(hs_test::readManifestRecords(dir / "plain")[0].contains("shape"));
}

TEST(Shape, OutOfRangeFactorsNameRowAndColumnOrClamp) {
  TempDir dir;
  hs_test::writeBytes(dir / "p.csv", "id,shape_length_little\na,1.0\nb,1.6\n");
  hs_test::CliRun r = hs_test::runCli("generate --poses " + dir / "p.csv" +
                                      " --mesh none --maps none --quiet --out " + dir / "o");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("p.csv: row 2, column 'shape_length_little': factor 1.6 outside the "
                          "shape range [0.7, 1.3]"),
            std::string::npos)
      << r.output;
  hs_test::CliRun c =
      hs_test::runCli("generate --poses " + dir / "p.csv" +
                      " --clamp --mesh none --maps none --quiet --out " + dir / "c");
  ASSERT_EQ(c.status, 0) << c.output;
  EXPECT_FLOAT_EQ(hs_test::readManifestRecords(dir / "c")[1]["shape"]["length_little"].get<float>(),
                  1.3f);
  hs_test::writeBytes(dir / "d.csv", "shape_scale,shape_scale\n1,1\n");
  hs_test::CliRun d = hs_test::runCli("generate --poses " + dir / "d.csv" +
                                      " --mesh none --maps none --quiet --out " + dir / "d");
  EXPECT_EQ(d.status, 1);
  EXPECT_NE(d.output.find("column 2 'shape_scale': duplicate column"), std::string::npos)
      << d.output;
}

TEST(Shape, SampledShapesRoundTripThroughThePoseFile) {
  // `sample --shapes sample` writes the factors as columns; generate from that file makes the
  // same meshes as generate sampling directly.
  TempDir dir;
  ASSERT_EQ(
      hs_test::runCli("sample --count 6 --seed 4 --shapes sample --out " + dir / "s.csv").status,
      0);
  ASSERT_EQ(
      hs_test::runCli("sample --count 6 --seed 4 --shapes sample --out " + dir / "s.npy").status,
      0);
  const hs::NpyArray arr = hs::readNpy(dir / "s.npy");
  ASSERT_EQ(arr.shape, (std::vector<size_t>{6, size_t(hs::kNumDofs + hs::kShapeDims)}));
  for (const char* src : {"csv", "npy"}) {
    ASSERT_EQ(hs_test::runCli(std::string("generate --poses ") + dir / "s." + src +
                              " --mesh npy --maps none --backend tbb --quiet --out " + dir / src)
                  .status,
              0);
  }
  ASSERT_EQ(hs_test::runCli("generate --sample prior --count 6 --seed 4 --shapes sample "
                            "--mesh npy --maps none --backend tbb --quiet --out " +
                            dir / "direct")
                .status,
            0);
  const std::string direct = hs_test::readBytes(dir / "direct/vertices.npy");
  EXPECT_EQ(hs_test::readBytes(dir / "csv/vertices.npy"), direct);
  EXPECT_EQ(hs_test::readBytes(dir / "npy/vertices.npy"), direct);
  const std::vector<nlohmann::json> m = hs_test::readManifestRecords(dir / "direct");
  ASSERT_EQ(m.size(), 6u);
  EXPECT_NE(m[0]["shape"]["scale"].get<float>(), 1.0f);
  EXPECT_EQ(m[0]["shape"], hs_test::readManifestRecords(dir / "csv")[0]["shape"]);
}

} // namespace
