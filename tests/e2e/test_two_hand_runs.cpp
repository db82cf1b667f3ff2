// `generate --hands 2` (host/job/two_hands.h) through the program: both hands recorded (42
// keypoints, the second hand's record, its mesh file the mirror image of the hand its DOFs pose),
// their parts apart in the maps and each hand's box from its own parts, keypoints behind the
// other hand not visible (rays cast against its mesh), the same bytes for threads and shards and
// the same hands for every back end, and the combinations it does not take refused.
#include "host/eval/posed_mesh.h"
#include "host/io/mesh_io.h"
#include "host/model/dofs.h"
#include "host/model/topology.h"
#include "host/render/mesh_audit.h"
#include "host/render/scene_object.h"
#include "tests/exr_test_support.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using hs_test::D3;
using hs_test::TempDir;

namespace {

std::vector<uint32_t> readPart(const std::string& path, int& w, int& h) {
  return hs_test::readUintChannel(path, "part", w, h);
}

std::vector<float> dofsOf(const nlohmann::json& dofs) {
  std::vector<float> pose(hs::kNumDofs);
  for (int d = 0; d < hs::kNumDofs; ++d) pose[size_t(d)] = dofs[hs::dofTable()[d].name];
  return pose;
}

TEST(TwoHandRuns, BothHandsAreRecordedWithTheirPartsBoxesAndMeshes) {
  TempDir dir;
  const std::string out = dir / "run";
  ASSERT_EQ(hs_test::runCli("generate --poses " + hs_test::dataFile("gestures.csv") +
                            " --hands 2 --camera palm,back --backend tbb --quiet --out " + out)
                .status,
            0);
  const std::vector<nlohmann::json> recs = hs_test::readManifestRecords(out);
  ASSERT_EQ(recs.size(), 13u);
  const hs::HandProfile& prof = hs_test::defaultProfile();
  const hs::Topology topo = hs::buildTopology(hs::kDefaultTess, prof.rig);
  const uint32_t offset = hs::kSecondHandPartOffset, n = uint32_t(hs::partNames().size());
  const uint32_t forearm = hs::forearmPartId();
  size_t left_pixels = 0;
  for (const nlohmann::json& r : recs) {
    ASSERT_EQ(r["keypoints_hand"].size(), 42u);
    ASSERT_TRUE(r.contains("second_hand"));
    EXPECT_EQ(r["second_hand"]["side"], "left");
    // Its mesh file: the mirror image of the right hand its DOFs pose, wound the other way.
    const hs::MeshData left = hs::readPly(out + "/" + std::string(r["files"]["mesh_left"]));
    const hs::PosedBatch m = hs::posedMesh(prof, topo, dofsOf(r["second_hand"]["dofs"]).data());
    ASSERT_EQ(left.positions.size(), m.positions.size());
    for (size_t k = 0; k < left.positions.size(); ++k)
      ASSERT_EQ(left.positions[k], k % 3 == 0 ? -m.positions[k] : m.positions[k]) << k;
    EXPECT_EQ(left.indices, topo.indices_mirrored);
    for (const nlohmann::json& v : r["views"]) {
      ASSERT_EQ(v["keypoints_2d"].size(), 42u);
      ASSERT_EQ(v["visible"].size(), 42u);
      int w = 0, h = 0;
      const std::vector<uint32_t> part = readPart(out + "/" + std::string(v["file"]), w, h);
      // Each hand's box is the extent of its own parts (the forearms left out).
      auto box = [&](uint32_t lo) {
        int x0 = w, y0 = h, x1 = -1, y1 = -1;
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x) {
            const uint32_t p = part[size_t(y) * size_t(w) + size_t(x)];
            if (p > lo && p < lo + n && p != lo + forearm)
              x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y),
              y1 = std::max(y1, y);
          }
        return x1 < 0 ? nlohmann::json() : nlohmann::json({x0, y0, x1 + 1, y1 + 1});
      };
      EXPECT_EQ(v["bbox"], box(0));
      EXPECT_EQ(v["bbox_left"], box(offset));
      for (uint32_t p : part) {
        ASSERT_TRUE(p < n || (p > offset && p < offset + n)) << p;
        left_pixels += p > offset;
      }
    }
  }
  EXPECT_GT(left_pixels, 1000u);
  const nlohmann::json ds = nlohmann::json::parse(std::ifstream(out + "/dataset.json"));
  EXPECT_EQ(ds["hands"]["count"], 2);
  EXPECT_EQ(ds["hands"]["left_part_offset"], offset);
}

// The depth at which the ray through pixel (u, v) of camera `cam` (a manifest record) meets
// triangle abc (camera space), or +infinity.
double rayZ(double u, double v, const nlohmann::json& cam, D3 a, D3 b, D3 c) {
  return hs_test::rayDepth(u, v, cam["fx"], cam["fy"], cam["cx"], cam["cy"], a, b, c);
}

TEST(TwoHandRuns, KeypointsBehindTheOtherHandAreNotVisible) {
  TempDir dir;
  const std::string out = dir / "run";
  ASSERT_EQ(hs_test::runCli("generate --sample prior --count 16 --seed 3 --hands 2 --camera "
                            "palm,back --maps none --mesh none --quiet --out " +
                            out)
                .status,
            0);
  const hs::HandProfile& prof = hs_test::defaultProfile();
  const hs::Topology topo = hs::buildTopology(hs::kDefaultTess, prof.rig);
  size_t hidden = 0;
  for (const nlohmann::json& r : hs_test::readManifestRecords(out)) {
    // Each hand's mesh in the scene: the first as its DOFs pose it, the second mirrored.
    for (int hand = 0; hand < 2; ++hand) {
      const std::vector<float> dofs = dofsOf(hand ? r["dofs"] : r["second_hand"]["dofs"]);
      const bool mirrored = hand == 0; // the occluder of hand `hand`'s keypoints: the other
      const hs::PosedBatch m = hs::posedMesh(prof, topo, dofs.data());
      const std::vector<uint32_t>& tri = mirrored ? topo.indices_mirrored : topo.indices;
      for (const nlohmann::json& view : r["views"]) {
        const nlohmann::json& cam = view["camera"];
        const std::vector<double> c = cam["camera_from_hand"];
        std::vector<D3> p(topo.vertex_count);
        for (size_t k = 0; k < p.size(); ++k) {
          const double x = (mirrored ? -1.0 : 1.0) * m.positions[3 * k], y = m.positions[3 * k + 1],
                       z = m.positions[3 * k + 2];
          p[k] = {c[0] * x + c[1] * y + c[2] * z + c[3], c[4] * x + c[5] * y + c[6] * z + c[7],
                  c[8] * x + c[9] * y + c[10] * z + c[11]};
        }
        auto occluderZ = [&](double u, double v) {
          double best = INFINITY;
          for (size_t t = 0; t < tri.size(); t += 3)
            best = std::min(best, rayZ(u, v, cam, p[tri[t]], p[tri[t + 1]], p[tri[t + 2]]));
          return best;
        };
        for (int k = 0; k < 21; ++k) {
          const int j = 21 * hand + k;
          if (view["keypoints_2d"][j].is_null()) continue;
          const double u = view["keypoints_2d"][j][0], v = view["keypoints_2d"][j][1];
          const double z = view["keypoints_camera"][j][2];
          bool behind = true;
          for (double du : {-1.5, 0.0, 1.5})
            for (double dv : {-1.5, 0.0, 1.5})
              behind = behind && occluderZ(u + du, v + dv) < z - 40;
          if (!behind) continue;
          ++hidden;
          EXPECT_FALSE(bool(view["visible"][j])) << r["id"] << " keypoint " << j;
        }
      }
    }
  }
  std::printf("  %zu keypoints behind the other hand: none visible\n", hidden);
  EXPECT_GT(hidden, 20u);
}

TEST(TwoHandRuns, SameBytesForThreadsChunksAndShardsSameHandsForBackEnds) {
  TempDir dir;
  const std::string base = "generate --sample prior --count 10 --seed 8 --hands 2 --camera palm "
                           "--quiet --backend tbb ";
  ASSERT_EQ(hs_test::runCli(base + "--threads 1 --out " + (dir / "a")).status, 0);
  ASSERT_EQ(hs_test::runCli(base + "--threads 2 --chunk 3 --out " + (dir / "b")).status, 0);
  EXPECT_EQ(hs_test::treeDifference(dir / "a", dir / "b"), "");
  for (const char* k : {"0/2", "1/2"})
    ASSERT_EQ(hs_test::runCli(base + "--shard " + k + " --out " + (dir / "s")).status, 0);
  ASSERT_EQ(hs_test::runCli("merge " + (dir / "s")).status, 0);
  EXPECT_EQ(hs_test::treeDifference(dir / "a", dir / "s"), "");
  if (hs_test::openClUsable()) {
    std::string cl = base;
    cl.replace(cl.find("--backend tbb"), 13, "--backend opencl");
    ASSERT_EQ(hs_test::runCli(cl + "--out " + (dir / "cl")).status, 0);
    const std::vector<nlohmann::json> a = hs_test::readManifestRecords(dir / "a");
    const std::vector<nlohmann::json> c = hs_test::readManifestRecords(dir / "cl");
    ASSERT_EQ(a.size(), c.size());
    for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i]["second_hand"], c[i]["second_hand"]);
  }
}

// Two hands and an object: the object is placed against both (no vertex of either hand inside
// its mesh: winding numbers), and part.amodal is both hands without the object, bit for bit.
TEST(TwoHandRuns, AnObjectBesideTwoHandsStaysOutOfBoth) {
  TempDir dir;
  const std::string base = "generate --poses " + hs_test::dataFile("gestures.csv") +
                           " --hands 2 --camera palm --mesh none --quiet --backend tbb ";
  ASSERT_EQ(hs_test::runCli(base + "--object mixed --out " + (dir / "o")).status, 0);
  ASSERT_EQ(hs_test::runCli(base + "--out " + (dir / "n")).status, 0);
  const hs::HandProfile& prof = hs_test::defaultProfile();
  const hs::Topology topo = hs::buildTopology(16, prof.rig);
  const std::vector<nlohmann::json> recs = hs_test::readManifestRecords(dir / "o");
  ASSERT_EQ(recs.size(), 13u);
  for (const nlohmann::json& r : recs) {
    const nlohmann::json& o = r["object"];
    hs::SceneObject obj;
    obj.kind = hs::parseObjectKind(o["kind"]);
    for (size_t k = 0; k < o["size_mm"].size(); ++k) obj.size[k] = o["size_mm"][k];
    for (int k = 0; k < 3; ++k) obj.centre[k] = o["centre_mm"][k];
    for (int k = 0; k < 9; ++k) obj.rotation[k] = o["rotation"][k];
    hs::ObjectMesh mesh;
    hs::objectMesh(obj, mesh);
    const hs::AuditMesh om{mesh.positions.data(), mesh.positions.size() / 3, mesh.indices.data(),
                           mesh.indices.size() / 3, nullptr};
    // Farther from its centre than this, a point is outside the object.
    const double reach = std::sqrt(obj.size[0] * obj.size[0] + obj.size[1] * obj.size[1] +
                                   obj.size[2] * obj.size[2]) +
                         obj.size[0] + 2;
    for (int hand = 0; hand < 2; ++hand) {
      const std::vector<float> dofs = dofsOf(hand ? r["second_hand"]["dofs"] : r["dofs"]);
      const hs::PosedBatch m = hs::posedMesh(prof, topo, dofs.data());
      for (size_t v = 0; v < topo.vertex_count; ++v) {
        const double p[3] = {(hand ? -1.0 : 1.0) * m.positions[3 * v], m.positions[3 * v + 1],
                             m.positions[3 * v + 2]};
        const double dx = p[0] - obj.centre[0], dy = p[1] - obj.centre[1],
                     dz = p[2] - obj.centre[2];
        if (std::sqrt(dx * dx + dy * dy + dz * dz) > reach) continue;
        ASSERT_LT(hs::windingNumber(om, p), 0.5) << r["id"] << " hand " << hand << " vertex " << v;
      }
    }
    const std::string file = r["views"][0]["file"];
    int w = 0, h = 0;
    EXPECT_EQ(hs_test::readUintChannel((dir / "o") + "/" + file, "part.amodal", w, h),
              hs_test::readUintChannel((dir / "n") + "/" + file, "part", w, h))
        << file;
  }
}

// Pose files with a second hand: `sample --hands 2` writes its left_* columns, and rendering
// that file with --hands 2 gives the sampled run's maps and meshes byte for byte (the second
// hands the file's: arrangement "file", one draw); bad second-hand columns are refused naming
// the file, row and column, before anything is written.
TEST(TwoHandRuns, PoseFilesCarryTheSecondHand) {
  TempDir dir;
  const std::string csv = dir / "two.csv";
  ASSERT_EQ(hs_test::runCli("sample --mode prior --count 8 --seed 4 --hands 2 --quiet --out " + csv)
                .status,
            0);
  const std::string header = hs_test::readBytes(csv).substr(0, hs_test::readBytes(csv).find('\n'));
  EXPECT_NE(header.find(",left_thumb_ip_flex"), std::string::npos) << header;
  const std::string common = " --hands 2 --camera palm --backend tbb --quiet ";
  ASSERT_EQ(hs_test::runCli("generate --poses " + csv + common + "--out " + (dir / "file")).status,
            0);
  ASSERT_EQ(hs_test::runCli("generate --sample prior --count 8 --seed 4" + common + "--out " +
                            (dir / "sampled"))
                .status,
            0);
  auto a = hs_test::tree(dir / "file"), b = hs_test::tree(dir / "sampled");
  size_t compared = 0;
  for (const auto& [rel, bytes] : a)
    if (rel.rfind("maps/", 0) == 0 || rel.rfind("meshes/", 0) == 0) {
      EXPECT_TRUE(b.count(rel) && b[rel] == bytes) << rel;
      ++compared;
    }
  EXPECT_EQ(compared, 8u * 3); // a map and two meshes per pose
  const std::vector<nlohmann::json> f = hs_test::readManifestRecords(dir / "file");
  const std::vector<nlohmann::json> g = hs_test::readManifestRecords(dir / "sampled");
  ASSERT_EQ(f.size(), 8u);
  for (size_t i = 0; i < f.size(); ++i) {
    EXPECT_EQ(f[i]["second_hand"]["arrangement"], "file");
    EXPECT_EQ(f[i]["second_hand"]["dofs"], g[i]["second_hand"]["dofs"]);
    EXPECT_EQ(f[i]["keypoints_hand"], g[i]["keypoints_hand"]);
  }
  // Refused, nothing written: the file without --hands 2; a header short of one left_ column; a
  // second hand's value beyond its limits; --hands 2 into a .npy.
  const hs_test::CliRun one = hs_test::runCli("generate --poses " + csv + " --out " + (dir / "x"));
  EXPECT_NE(one.status, 0);
  EXPECT_NE(one.output.find("give --hands 2"), std::string::npos) << one.output;
  const std::string text = hs_test::readBytes(csv);
  std::vector<std::string> lines;
  for (size_t at = 0, next; at < text.size(); at = next + 1) {
    next = text.find('\n', at);
    lines.push_back(text.substr(at, next - at));
    if (next == std::string::npos) break;
  }
  // Without its last column (left_tz) in every line.
  std::string cut;
  for (const std::string& l : lines)
    if (!l.empty()) cut += l.substr(0, l.rfind(',')) + "\n";
  hs_test::writeBytes(dir / "cut.csv", cut);
  const hs_test::CliRun missing =
      hs_test::runCli("generate --poses " + (dir / "cut.csv") + " --hands 2 --out " + (dir / "x"));
  EXPECT_NE(missing.status, 0);
  EXPECT_NE(missing.output.find("'left_tz' is missing"), std::string::npos) << missing.output;
  // Row 2's left_index_mcp_flex (column 28: after the id and 26 DOFs) beyond its limits.
  std::vector<std::string> cols;
  for (size_t at = 0, next;; at = next + 1) {
    next = lines[2].find(',', at);
    cols.push_back(lines[2].substr(at, next == std::string::npos ? next : next - at));
    if (next == std::string::npos) break;
  }
  cols[27] = "500";
  std::string row;
  for (size_t k = 0; k < cols.size(); ++k) row += (k ? "," : "") + cols[k];
  lines[2] = row;
  std::string bad;
  for (const std::string& l : lines)
    if (!l.empty()) bad += l + "\n";
  hs_test::writeBytes(dir / "bad.csv", bad);
  const hs_test::CliRun limit =
      hs_test::runCli("generate --poses " + (dir / "bad.csv") + " --hands 2 --out " + (dir / "x"));
  EXPECT_NE(limit.status, 0);
  EXPECT_NE(limit.output.find("row 2, column 'left_index_mcp_flex'"), std::string::npos)
      << limit.output;
  const hs_test::CliRun npy =
      hs_test::runCli("sample --count 2 --hands 2 --out " + (dir / "two.npy"));
  EXPECT_NE(npy.status, 0);
  EXPECT_NE(npy.output.find(".csv"), std::string::npos) << npy.output;
  EXPECT_FALSE(fs::exists(dir / "x"));
  EXPECT_FALSE(fs::exists(dir / "two.npy"));
}

TEST(TwoHandRuns, CombinationsItDoesNotTakeAreRefused) {
  TempDir dir;
  const std::string base =
      "generate --poses " + hs_test::dataFile("gestures.csv") + " --hands 2 --out " + (dir / "x");
  for (const char* extra : {"--hand left", "--object sphere --grasp", "--mesh npy", "--hands 3"}) {
    const hs_test::CliRun r = hs_test::runCli(base + " " + extra);
    EXPECT_NE(r.status, 0) << extra;
    EXPECT_NE(r.output.find("--hands"), std::string::npos) << extra << ": " << r.output;
    EXPECT_FALSE(fs::exists(dir / "x")) << extra;
  }
}

} // namespace
