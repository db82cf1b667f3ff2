// `generate --object` (host/render/scene_object.h) through the program: the object adds only
// its own pixels (nearer surfaces) to the maps, the amodal part map is the hand rendered alone,
// keypoints behind the object are not visible (rays cast against its mesh), the object is the
// same whatever the back end, thread count and tessellation, a left hand gets the mirror image,
// and the object is recorded (a resume with another is refused).
#include "host/eval/posed_mesh.h"
#include "host/model/dofs.h"
#include "host/poses/pose_io.h"
#include "host/render/scene_object.h"
#include "host/sinks/output_sink.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>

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

struct Maps {
  int w = 0, h = 0;
  std::vector<float> z;
  std::vector<uint32_t> part, amodal;
  bool has_amodal = false;
};

Maps readMaps(const std::string& path) {
  Imf::InputFile file(path.c_str());
  const Imath::Box2i dw = file.header().dataWindow();
  Maps m;
  m.w = dw.max.x - dw.min.x + 1;
  m.h = dw.max.y - dw.min.y + 1;
  const size_t n = size_t(m.w) * size_t(m.h);
  m.z.resize(n);
  m.part.resize(n);
  m.amodal.resize(n);
  m.has_amodal = file.header().channels().findChannel("part.amodal") != nullptr;
  Imf::FrameBuffer fb;
  fb.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(m.z.data()), sizeof(float),
                            sizeof(float) * size_t(m.w)));
  fb.insert("part", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(m.part.data()), sizeof(uint32_t),
                               sizeof(uint32_t) * size_t(m.w)));
  if (m.has_amodal)
    fb.insert("part.amodal", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(m.amodal.data()),
                                        sizeof(uint32_t), sizeof(uint32_t) * size_t(m.w)));
  file.setFrameBuffer(fb);
  file.readPixels(dw.min.y, dw.max.y);
  return m;
}

nlohmann::json readJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

std::string gestures(const std::string& out, const std::string& extra) {
  return "generate --poses " + hs_test::dataFile("gestures.csv") +
         " --camera palm,back,thumb --mesh none --quiet --out " + out + " " + extra;
}

hs::SceneObject objectOf(const nlohmann::json& rec) {
  const nlohmann::json& o = rec.at("object");
  hs::SceneObject s;
  s.kind = hs::parseObjectKind(o.at("kind").get<std::string>());
  for (size_t k = 0; k < o.at("size_mm").size(); ++k) s.size[k] = o["size_mm"][k];
  for (int k = 0; k < 3; ++k) s.centre[k] = o["centre_mm"][k];
  for (int k = 0; k < 9; ++k) s.rotation[k] = o["rotation"][k];
  return s;
}

TEST(ObjectRuns, ObjectAddsOnlyNearerPixelsAndAmodalIsTheHandAlone) {
  TempDir dir;
  const std::string with = dir / "with", without = dir / "without";
  ASSERT_EQ(hs_test::runCli(gestures(with, "--object mixed")).status, 0);
  ASSERT_EQ(hs_test::runCli(gestures(without, "")).status, 0);
  const uint32_t object = hs::objectPartId();
  size_t views = 0, object_pixels = 0, hidden_hand = 0;
  for (const auto& entry : fs::directory_iterator(with + "/maps")) {
    const std::string name = entry.path().filename().string();
    const Maps a = readMaps(entry.path().string()), b = readMaps(without + "/maps/" + name);
    ASSERT_TRUE(a.has_amodal) << name;
    ASSERT_FALSE(b.has_amodal) << name;
    ++views;
    for (size_t p = 0; p < a.z.size(); ++p) {
      // The amodal part map is the hand rendered alone, bit for bit.
      ASSERT_EQ(a.amodal[p], b.part[p]) << name << " pixel " << p;
      if (a.part[p] == object) {
        ++object_pixels;
        ASSERT_TRUE(a.z[p] <= b.z[p]) << name << " pixel " << p; // in front of what it hides
        hidden_hand += b.part[p] != 0;
      } else {
        // Elsewhere nothing changed: the visible hand is inside its amodal map.
        ASSERT_EQ(a.part[p], b.part[p]) << name << " pixel " << p;
        ASSERT_EQ(a.z[p], b.z[p]) << name << " pixel " << p;
      }
    }
  }
  EXPECT_EQ(views, 39u);
  EXPECT_GT(object_pixels, 0u);
  EXPECT_GT(hidden_hand, 0u); // some object hides some of the hand
  // Recorded: dataset.json names the object's part id, run.json the kind and seed, every pose
  // its object.
  const nlohmann::json ds = readJson(with + "/dataset.json");
  EXPECT_EQ(ds["object"]["kind"], "mixed");
  EXPECT_EQ(ds["object"]["part_id"], object);
  EXPECT_EQ(readJson(with + "/run.json")["object"]["kind"], "mixed");
  EXPECT_FALSE(readJson(without + "/dataset.json").contains("object"));
  for (const nlohmann::json& rec : hs_test::readManifestRecords(with)) {
    ASSERT_TRUE(rec.contains("object"));
    EXPECT_NE(rec["object"]["kind"], "mixed"); // a primitive per pose
  }
}

// The depth at which the ray through pixel (u, v) of camera `cam` (a manifest record) meets
// triangle abc (camera space), or +infinity.
double rayZ(double u, double v, const nlohmann::json& cam, D3 a, D3 b, D3 c) {
  return hs_test::rayDepth(u, v, cam["fx"], cam["fy"], cam["cx"], cam["cy"], a, b, c);
}

TEST(ObjectRuns, KeypointsBehindTheObjectAreNotVisible) {
  TempDir dir;
  const std::string with = dir / "with", without = dir / "without";
  const std::string run = "generate --sample prior --count 24 --seed 9 --camera palm,thumb "
                          "--maps none --mesh none --quiet --out ";
  ASSERT_EQ(hs_test::runCli(run + with + " --object mixed").status, 0);
  ASSERT_EQ(hs_test::runCli(run + without).status, 0);
  const std::vector<nlohmann::json> a = hs_test::readManifestRecords(with);
  const std::vector<nlohmann::json> b = hs_test::readManifestRecords(without);
  ASSERT_EQ(a.size(), 24u);
  ASSERT_EQ(b.size(), 24u);
  size_t hidden = 0, clear = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    hs::ObjectMesh mesh;
    hs::objectMesh(objectOf(a[i]), mesh);
    for (size_t v = 0; v < a[i]["views"].size(); ++v) {
      const nlohmann::json& view = a[i]["views"][v];
      const nlohmann::json& cam = view["camera"];
      const std::vector<double> m = cam["camera_from_hand"];
      std::vector<D3> p(mesh.positions.size() / 3);
      for (size_t k = 0; k < p.size(); ++k) {
        const double x = mesh.positions[3 * k], y = mesh.positions[3 * k + 1],
                     z = mesh.positions[3 * k + 2];
        p[k] = {m[0] * x + m[1] * y + m[2] * z + m[3], m[4] * x + m[5] * y + m[6] * z + m[7],
                m[8] * x + m[9] * y + m[10] * z + m[11]};
      }
      // The object's nearest z along the ray through (u, v).
      auto objectZ = [&](double u, double vv) {
        double best = INFINITY;
        for (size_t t = 0; t < mesh.indices.size(); t += 3)
          best = std::min(best, rayZ(u, vv, cam, p[mesh.indices[t]], p[mesh.indices[t + 1]],
                                     p[mesh.indices[t + 2]]));
        return best;
      };
      for (int k = 0; k < 21; ++k) {
        const double u = view["keypoints_2d"][k][0], vv = view["keypoints_2d"][k][1];
        const double z = view["keypoints_camera"][k][2];
        if (!std::isfinite(u)) continue;
        // Decided the same way over the keypoint's pixel and its neighbours: clearly behind the
        // object (40 mm: more than any keypoint's margin), or clear of it.
        bool behind = true, off = true;
        for (double du : {-1.5, 0.0, 1.5})
          for (double dv : {-1.5, 0.0, 1.5}) {
            const double oz = objectZ(u + du, vv + dv);
            behind = behind && oz < z - 40;
            off = off && !std::isfinite(oz);
          }
        const bool visible = view["visible"][k];
        if (behind) {
          ++hidden;
          EXPECT_FALSE(visible) << "pose " << i << " view " << v << " keypoint " << k;
        } else if (off) {
          ++clear;
          EXPECT_EQ(visible, bool(b[i]["views"][v]["visible"][k]))
              << "pose " << i << " view " << v << " keypoint " << k;
        }
      }
    }
  }
  std::printf("  %zu keypoints behind an object (not visible), %zu clear of it (as without)\n",
              hidden, clear);
  EXPECT_GT(hidden, 10u);
  EXPECT_GT(clear, 100u);
}

TEST(ObjectRuns, SameObjectsForEveryBackEndThreadCountAndTessellation) {
  TempDir dir;
  const std::string base = "generate --sample prior --count 10 --seed 3 --object mixed --camera "
                           "palm --mesh none --quiet ";
  ASSERT_EQ(hs_test::runCli(base + "--backend tbb --threads 1 --out " + (dir / "t1")).status, 0);
  ASSERT_EQ(hs_test::runCli(base + "--backend tbb --threads 2 --out " + (dir / "t2")).status, 0);
  ASSERT_EQ(hs_test::runCli(base + "--backend serial --tess 16 --out " + (dir / "t16")).status, 0);
  EXPECT_EQ(hs_test::treeDifference(dir / "t1", dir / "t2"), "");
  // Small chunks, and shards merged: the same bytes.
  ASSERT_EQ(hs_test::runCli(base + "--backend tbb --chunk 3 --out " + (dir / "c3")).status, 0);
  EXPECT_EQ(hs_test::treeDifference(dir / "t2", dir / "c3"), "");
  for (const char* k : {"0/2", "1/2"})
    ASSERT_EQ(
        hs_test::runCli(base + "--backend tbb --shard " + k + " --out " + (dir / "sh")).status, 0);
  ASSERT_EQ(hs_test::runCli("merge " + (dir / "sh")).status, 0);
  EXPECT_EQ(hs_test::treeDifference(dir / "t2", dir / "sh"), "");
  const std::vector<nlohmann::json> a = hs_test::readManifestRecords(dir / "t1");
  const std::vector<nlohmann::json> c = hs_test::readManifestRecords(dir / "t16");
  ASSERT_EQ(a.size(), c.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i]["object"], c[i]["object"]) << i;
  // OpenCL's meshes differ from the CPU's in the last bits (docs/architecture.md "Back ends"),
  // its objects not at all: they are placed against the serial evaluator's mesh.
  if (hs_test::openClUsable()) {
    ASSERT_EQ(hs_test::runCli(base + "--backend opencl --tess 16 --out " + (dir / "cl")).status, 0);
    const std::vector<nlohmann::json> d = hs_test::readManifestRecords(dir / "cl");
    ASSERT_EQ(a.size(), d.size());
    for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i]["object"], d[i]["object"]) << i;
  }
}

// The sensor sees the object: on the object's pixels its depth is mostly valid and near the
// clean depth (a time-of-flight model: noise of a few mm, invalid edges).
TEST(ObjectRuns, TheSensorSeesTheObject) {
  TempDir dir;
  ASSERT_EQ(hs_test::runCli(gestures(dir / "s", "--object sphere --sensor kinect-azure")).status,
            0);
  size_t on_object = 0, near = 0;
  for (const auto& entry : fs::directory_iterator((dir / "s") + "/maps")) {
    if (entry.path().extension() != ".exr") continue;
    const Maps m = readMaps(entry.path().string());
    Imf::InputFile file(entry.path().c_str());
    std::vector<float> sensor(m.z.size());
    Imf::FrameBuffer fb;
    fb.insert("Z.sensor", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(sensor.data()),
                                     sizeof(float), sizeof(float) * size_t(m.w)));
    file.setFrameBuffer(fb);
    file.readPixels(file.header().dataWindow().min.y, file.header().dataWindow().max.y);
    for (size_t p = 0; p < m.z.size(); ++p) {
      if (m.part[p] != hs::objectPartId()) continue;
      ++on_object;
      near += sensor[p] > 0 && std::fabs(sensor[p] - m.z[p]) < 20;
    }
  }
  ASSERT_GT(on_object, 1000u);
  EXPECT_GT(near, on_object * 8 / 10) << near << " of " << on_object;
}

TEST(ObjectRuns, LeftHandsGetTheMirrorImage) {
  TempDir dir;
  const std::string base = "generate --sample prior --count 6 --seed 5 --object mixed --camera "
                           "palm --mesh none --quiet --out ";
  ASSERT_EQ(hs_test::runCli(base + (dir / "r")).status, 0);
  ASSERT_EQ(hs_test::runCli(base + (dir / "l") + " --hand left").status, 0);
  const std::vector<nlohmann::json> r = hs_test::readManifestRecords(dir / "r");
  const std::vector<nlohmann::json> l = hs_test::readManifestRecords(dir / "l");
  ASSERT_EQ(r.size(), l.size());
  for (size_t i = 0; i < r.size(); ++i) {
    const hs::SceneObject a = objectOf(r[i]), b = objectOf(l[i]), m = a.mirrored();
    for (int k = 0; k < 3; ++k) EXPECT_DOUBLE_EQ(b.centre[k], m.centre[k]) << i;
    for (int k = 0; k < 9; ++k) EXPECT_DOUBLE_EQ(b.rotation[k], m.rotation[k]) << i;
    const std::string name = "maps/" + hs::poseStem(i) + "_palm.exr";
    const Maps x = readMaps((dir / "r") + "/" + name), y = readMaps((dir / "l") + "/" + name);
    for (int row = 0; row < x.h; ++row)
      for (int col = 0; col < x.w; ++col) {
        const size_t p = size_t(row) * size_t(x.w) + size_t(col);
        const size_t q = size_t(row) * size_t(x.w) + size_t(x.w - 1 - col);
        ASSERT_EQ(x.part[p], y.part[q]) << name << " " << row << "," << col;
        ASSERT_EQ(x.amodal[p], y.amodal[q]) << name << " " << row << "," << col;
      }
  }
}

// --grasp: the manifest's dofs are the closed poses (changed from the file's), within limits,
// its object records the contacts, the same for one or two threads and any back end; without
// --object it is refused before anything is written.
TEST(ObjectRuns, GraspRunsRecordTheClosedPosesAndContacts) {
  TempDir dir;
  const std::string base = "generate --poses " + hs_test::dataFile("gestures.csv") +
                           " --object mixed --grasp --camera palm --mesh none --quiet ";
  ASSERT_EQ(hs_test::runCli(base + "--backend tbb --threads 1 --out " + (dir / "a")).status, 0);
  ASSERT_EQ(hs_test::runCli(base + "--backend tbb --threads 2 --out " + (dir / "b")).status, 0);
  EXPECT_EQ(hs_test::treeDifference(dir / "a", dir / "b"), "");
  const std::vector<nlohmann::json> a = hs_test::readManifestRecords(dir / "a");
  ASSERT_EQ(a.size(), 13u);
  const hs::HandProfile& prof = hs_test::defaultProfile();
  const hs::PoseBatch input = hs::readPoses(hs_test::dataFile("gestures.csv"), prof);
  size_t changed = 0, touching = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const nlohmann::json& o = a[i]["object"];
    ASSERT_EQ(o["contacts"].size(), 5u);
    for (const nlohmann::json& c : o["contacts"]) {
      EXPECT_EQ(c["point_mm"].size(), 3u);
      EXPECT_EQ(bool(c["touching"]), double(c["gap_mm"]) <= 0.5);
      EXPECT_GE(double(c["gap_mm"]), 0.0);
      touching += bool(c["touching"]);
    }
    for (int d = 0; d < hs::kNumDofs; ++d)
      changed += float(a[i]["dofs"][hs::dofTable()[d].name]) != input.pose(i)[d];
  }
  EXPECT_GT(changed, 13u * 5);
  EXPECT_GT(touching, 13u * 3);
  EXPECT_EQ(readJson((dir / "a") + "/dataset.json")["object"]["grasp"], true);
  EXPECT_EQ(readJson((dir / "a") + "/run.json")["object"]["grasp"], true);
  if (hs_test::openClUsable()) {
    ASSERT_EQ(hs_test::runCli(base + "--backend opencl --out " + (dir / "cl")).status, 0);
    const std::vector<nlohmann::json> c = hs_test::readManifestRecords(dir / "cl");
    ASSERT_EQ(c.size(), a.size());
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i]["dofs"], c[i]["dofs"]) << i;
      EXPECT_EQ(a[i]["object"], c[i]["object"]) << i;
    }
  }
  const hs_test::CliRun bare = hs_test::runCli(
      "generate --poses " + hs_test::dataFile("gestures.csv") + " --grasp --out " + (dir / "no"));
  EXPECT_NE(bare.status, 0);
  EXPECT_NE(bare.output.find("--object"), std::string::npos) << bare.output;
  EXPECT_FALSE(fs::exists(dir / "no"));
}

TEST(ObjectRuns, ResumeWithAnotherObjectIsRefused) {
  TempDir dir;
  const std::string out = dir / "run";
  const std::string base = "generate --sample prior --count 4 --seed 2 --camera palm --mesh none "
                           "--quiet --out " +
                           out;
  ASSERT_EQ(hs_test::runCli(base + " --object sphere").status, 0);
  const std::string before = hs_test::readBytes(out + "/manifest.jsonl");
  const hs_test::CliRun again = hs_test::runCli(base + " --object box --resume");
  EXPECT_NE(again.status, 0) << again.output;
  EXPECT_EQ(hs_test::readBytes(out + "/manifest.jsonl"), before);
  const hs_test::CliRun bad = hs_test::runCli(base + "2 --object teapot");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("teapot"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(out + "2"));
}

} // namespace
