// Sensor models in runs (`generate --sensor`): the sensor depth beside the clean depth (EXR
// channel Z.sensor, maps/<index>_<camera>_sensor.png, dataset.json's model and seed), the same
// bytes whatever the threads, chunks, the serial and oneTBB back ends, shards + merge and
// resume; `ideal` writes exactly what a run without --sensor writes; bad sensor flags and files
// are refused before anything is written.
#include "host/io/png.h"
#include "tests/exr_test_support.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;
using hs_test::TempDir;
using hs_test::tree;
using hs_test::treeDifference;

namespace {

// The first n poses of data/poses.csv.
std::string posesHead(const TempDir& dir, size_t n) {
  const std::string path = dir / "poses.csv";
  std::ifstream in(hs_test::dataFile("poses.csv"));
  std::ofstream out(path);
  std::string line;
  for (size_t i = 0; i <= n && std::getline(in, line); ++i) out << line << '\n';
  return path;
}

// A camera 450 mm above the back of the hand (in the sensors' ranges), looking down at it,
// fingers up, 128 x 128.
std::string nearCamera(const TempDir& dir) {
  const std::string path = dir / "near.json";
  hs_test::writeBytes(path, R"({"name": "near", "fx": 150, "fy": 150, "cx": 64, "cy": 64,
    "width": 128, "height": 128,
    "camera_from_hand": [1, 0, 0, 0, 0, 0, 1, 80, 0, -1, 0, 450, 0, 0, 0, 1]})");
  return path;
}

std::string run(const std::string& poses, const std::string& camera, const std::string& out,
                const std::string& extra) {
  return "generate --poses " + poses + " --camera " + camera + " --out " + out +
         " --mesh none --preview --quiet --backend tbb " + extra;
}

std::vector<float> readChannel(const std::string& path, const char* name, int& w, int& h) {
  Imf::InputFile file(path.c_str());
  const Imath::Box2i dw = file.header().dataWindow();
  w = dw.max.x - dw.min.x + 1;
  h = dw.max.y - dw.min.y + 1;
  std::vector<float> z(size_t(w) * size_t(h), -1.0f);
  if (!file.header().channels().findChannel(name)) return {};
  Imf::FrameBuffer fb;
  fb.insert(name, Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(z.data()), sizeof(float),
                             sizeof(float) * size_t(w)));
  file.setFrameBuffer(fb);
  file.readPixels(dw.min.y, dw.max.y);
  return z;
}

TEST(SensorRuns, SensorDepthIsWrittenBesideTheCleanDepth) {
  TempDir dir;
  const std::string poses = posesHead(dir, 6), cam = nearCamera(dir);
  const hs_test::CliRun r = hs_test::runCli(
      run(poses, cam, dir / "out", "--maps exr,png16 --sensor kinect-v1 --sensor-seed 5"));
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json dataset =
      nlohmann::json::parse(hs_test::readBytes(dir / "out/dataset.json"));
  ASSERT_TRUE(dataset.contains("sensor")) << dataset.dump();
  EXPECT_EQ(dataset["sensor"]["model"]["name"], "kinect-v1");
  EXPECT_EQ(dataset["sensor"]["model"]["disparity"]["baseline_mm"], 75);
  EXPECT_EQ(dataset["sensor"]["seed"], 5);
  EXPECT_TRUE(dataset["conventions"].contains("depth_sensor"));
  size_t valid = 0, hand = 0;
  const std::vector<nlohmann::json> records = hs_test::readManifestRecords(dir / "out");
  ASSERT_EQ(records.size(), 6u);
  for (const nlohmann::json& rec : records) {
    const nlohmann::json& view = rec["views"][0];
    ASSERT_TRUE(view.contains("depth_sensor_png16")) << view.dump();
    int w = 0, h = 0;
    const std::string exr = dir / ("out/" + view["file"].get<std::string>());
    const std::vector<float> clean = hs_test::readZ(exr, w, h);
    const std::vector<float> sensor = readChannel(exr, "Z.sensor", w, h);
    ASSERT_EQ(sensor.size(), clean.size());
    const hs::Gray16Image png =
        hs::readPng16(dir / ("out/" + view["depth_sensor_png16"].get<std::string>()));
    ASSERT_EQ(png.pixels.size(), sensor.size());
    for (size_t p = 0; p < sensor.size(); ++p) {
      // The PNG is the channel in whole millimetres.
      EXPECT_EQ(png.pixels[p], sensor[p] > 0 ? uint16_t(std::nearbyint(sensor[p])) : 0) << p;
      const bool surface = std::isfinite(clean[p]);
      hand += surface;
      if (!(sensor[p] > 0)) continue;
      valid += surface;
      // A measurement of a surface point near the pixel: within the clean depths of the 9 x 9
      // pixels around it (the correlation window's fill reaches 3 px, past the silhouette too,
      // as block matching fattens the foreground; the pixel shift), give or take a few mm of
      // disparity steps. None away from the hand.
      const int i = int(p % size_t(w)), j = int(p / size_t(w));
      float lo = std::numeric_limits<float>::infinity(), hi = -lo;
      for (int b = std::max(0, j - 4); b <= std::min(h - 1, j + 4); ++b)
        for (int a = std::max(0, i - 4); a <= std::min(w - 1, i + 4); ++a) {
          const float c = clean[size_t(b) * size_t(w) + size_t(a)];
          if (std::isfinite(c)) lo = std::min(lo, c), hi = std::max(hi, c);
        }
      ASSERT_TRUE(std::isfinite(lo)) << "a measurement away from the hand at pixel " << p;
      EXPECT_GE(sensor[p], lo - 5.0f) << p;
      EXPECT_LE(sensor[p], hi + 5.0f) << p;
    }
  }
  EXPECT_GT(valid, hand / 2); // most of the hand is measured ...
  EXPECT_LT(valid, hand);     // ... not all: shadows, windows and edges leave holes
  // Without --sensor there is no channel and no file.
  ASSERT_EQ(hs_test::runCli(run(poses, cam, dir / "plain", "--maps exr,png16")).status, 0);
  int w = 0, h = 0;
  EXPECT_TRUE(readChannel(dir / "plain/maps/000000_near.exr", "Z.sensor", w, h).empty());
  EXPECT_FALSE(fs::exists(dir / "plain/maps/000000_near_sensor.png"));
}

TEST(SensorRuns, IdealWritesWhatARunWithoutASensorWrites) {
  TempDir dir;
  const std::string poses = posesHead(dir, 6), cam = nearCamera(dir);
  ASSERT_EQ(hs_test::runCli(run(poses, cam, dir / "plain", "")).status, 0);
  ASSERT_EQ(hs_test::runCli(run(poses, cam, dir / "ideal", "--sensor ideal")).status, 0);
  EXPECT_EQ(treeDifference(dir / "plain", dir / "ideal"), "");
}

TEST(SensorRuns, SameBytesForThreadsChunksBackEndsAndShards) {
  TempDir dir;
  const std::string poses = posesHead(dir, 24), cam = nearCamera(dir);
  for (const char* sensor : {"kinect-v1", "nguyen", "realsense-d435", "kinect-azure"}) {
    SCOPED_TRACE(sensor);
    const std::string s = std::string("--sensor ") + sensor + " --sensor-seed 11 ";
    const std::string whole = dir / (std::string("whole-") + sensor);
    ASSERT_EQ(hs_test::runCli(run(poses, cam, whole, s + "--threads 2 --chunk 64")).status, 0);
    const std::string one = dir / (std::string("one-") + sensor);
    ASSERT_EQ(hs_test::runCli(run(poses, cam, one, s + "--threads 1 --chunk 5")).status, 0);
    EXPECT_EQ(treeDifference(whole, one), "");
    const std::string serial = dir / (std::string("serial-") + sensor);
    std::string serial_cmd = run(poses, cam, serial, s);
    serial_cmd.replace(serial_cmd.find("--backend tbb"), 13, "--backend serial");
    ASSERT_EQ(hs_test::runCli(serial_cmd).status, 0);
    // The back end is in the run record; every map, preview and manifest line is the same.
    auto maps = [](const std::string& d) {
      auto t = tree(d);
      t.erase("run.json");
      return t;
    };
    EXPECT_TRUE(maps(whole) == maps(serial));
    // Shards, merged.
    const std::string shards = dir / (std::string("shards-") + sensor);
    for (const char* k : {"0/3", "1/3", "2/3"})
      ASSERT_EQ(hs_test::runCli(run(poses, cam, shards, s + "--shard " + k)).status, 0);
    ASSERT_EQ(hs_test::runCli("merge " + shards).status, 0);
    EXPECT_EQ(treeDifference(whole, shards), "");
  }
}

// The OpenCL back end: its meshes are oneTBB's within the documented tolerance (bit for bit on
// PoCL 3.1, which the tests check elsewhere); the views, backgrounds, long arm and sensor add no
// back-end dependence of their own: when the two runs' meshes are equal byte for byte, so is
// every other file (maps, sensor depth, previews, manifest).
TEST(SensorRuns, OpenClAddsNoDifferenceBeyondItsMeshes) {
  SKIP_WITHOUT_OPENCL();
  TempDir dir;
  auto cmd = [&](const std::string& backend) {
    return "generate --sample prior --count 16 --seed 5 --hand both --views 2 --sensor "
           "kinect-v1 --background wall --mesh ply --maps exr,png16 --preview --quiet --out " +
           (dir / backend) + " --backend " + backend;
  };
  ASSERT_EQ(hs_test::runCli(cmd("opencl")).status, 0);
  ASSERT_EQ(hs_test::runCli(cmd("tbb")).status, 0);
  auto a = tree(dir / "opencl"), b = tree(dir / "tbb");
  a.erase("run.json"), b.erase("run.json"); // names the back end
  size_t meshes = 0, differ = 0;
  for (const auto& [rel, bytes] : a)
    if (rel.rfind("meshes/", 0) == 0) ++meshes, differ += b[rel] != bytes;
  ASSERT_GT(meshes, 0u);
  if (differ > 0)
    GTEST_SKIP() << differ << " of " << meshes
                 << " meshes differ in their last bits on this OpenCL device (within the "
                    "documented tolerance); the views are not compared";
  EXPECT_TRUE(a == b) << treeDifference(dir / "opencl", dir / "tbb");
}

// Stopped by SIGINT after a few chunks, then resumed: the same bytes as one run.
TEST(SensorRuns, InterruptedThenResumedIsByteIdentical) {
  TempDir dir;
  const std::string poses = posesHead(dir, 120), cam = nearCamera(dir);
  const std::string args = run(poses, cam, dir / "out", "--sensor kinect-v1 --chunk 8");
  ASSERT_EQ(hs_test::runCli(run(poses, cam, dir / "whole", "--sensor kinect-v1 --chunk 8")).status,
            0);
  std::vector<std::string> argv = {HANDSYNTH_CLI};
  for (size_t a = 0, b; a < args.size(); a = b + 1) {
    b = args.find(' ', a);
    if (b == std::string::npos) b = args.size();
    if (b > a) argv.push_back(args.substr(a, b - a));
  }
  const pid_t pid = hs_test::spawn(argv, dir / "log.txt");
  const auto deadline = std::chrono::steady_clock::now() + hs_test::waitLimit(30);
  while (hs_test::manifestLines(dir / "out/manifest.jsonl") < 16 &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ::kill(pid, SIGINT);
  const hs_test::Exit e = hs_test::waitFor(pid);
  ASSERT_TRUE(e.exited);
  const size_t listed = hs_test::readManifestRecords(dir / "out").size();
  if (listed == 120) GTEST_SKIP() << "the run finished before the signal";
  EXPECT_EQ(e.status, 128 + SIGINT) << hs_test::readBytes(dir / "log.txt");
  const hs_test::CliRun resumed = hs_test::runCli(args + " --resume");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_EQ(treeDifference(dir / "whole", dir / "out"), "");
}

// A background (wall, table) is drawn into the maps with its own part id and recorded per view;
// the hand's annotations (boxes, keypoints, visibility) are those of the run without it; the same
// bytes for threads, chunks and shards.
TEST(SensorRuns, BackgroundsKeepTheHandsAnnotations) {
  TempDir dir;
  const std::string poses = posesHead(dir, 8), cam = nearCamera(dir);
  ASSERT_EQ(hs_test::runCli(run(poses, cam, dir / "plain", "--sensor nguyen")).status, 0);
  for (const char* kind : {"wall", "table"}) {
    SCOPED_TRACE(kind);
    const std::string out = dir / kind;
    const std::string args = std::string("--sensor nguyen --background ") + kind;
    ASSERT_EQ(hs_test::runCli(run(poses, cam, out, args + " --threads 2")).status, 0);
    const nlohmann::json dataset = nlohmann::json::parse(hs_test::readBytes(out + "/dataset.json"));
    EXPECT_EQ(dataset["background"]["kind"], kind);
    EXPECT_EQ(dataset["background"]["part_id"], 20); // one past the hand's parts
    const std::vector<nlohmann::json> plain = hs_test::readManifestRecords(dir / "plain");
    const std::vector<nlohmann::json> with = hs_test::readManifestRecords(out);
    ASSERT_EQ(plain.size(), with.size());
    for (size_t i = 0; i < with.size(); ++i) {
      const nlohmann::json& a = plain[i]["views"][0];
      const nlohmann::json& b = with[i]["views"][0];
      for (const char* key : {"bbox", "keypoints_2d", "keypoints_camera", "visible"})
        EXPECT_EQ(a[key], b[key]) << key;
      ASSERT_TRUE(b.contains("background"));
      EXPECT_EQ(b["background"]["kind"], kind);
      EXPECT_LT(b["background"]["offset_mm"].get<double>(), 0);
      // The clean depth: the hand's pixels as before, every other pixel the plane's (or, past
      // kBackgroundFarMm, still background), its sensor depth measured on the wall too.
      int w = 0, h = 0;
      const std::vector<float> z0 =
          hs_test::readZ(dir / ("plain/" + a["file"].get<std::string>()), w, h);
      const std::vector<float> z1 = hs_test::readZ(out + "/" + b["file"].get<std::string>(), w, h);
      const std::vector<float> s1 =
          readChannel(out + "/" + b["file"].get<std::string>(), "Z.sensor", w, h);
      size_t plane = 0, measured = 0;
      for (size_t p = 0; p < z0.size(); ++p) {
        if (std::isfinite(z0[p])) {
          EXPECT_EQ(z0[p], z1[p]) << p;
        } else if (std::isfinite(z1[p])) {
          ++plane;
          measured += s1[p] > 0;
        }
      }
      EXPECT_GT(plane, z0.size() / 4);
      EXPECT_GT(measured, plane / 2);
    }
    // The same bytes with one thread and small chunks, and from shards merged.
    const std::string one = out + "-one";
    ASSERT_EQ(hs_test::runCli(run(poses, cam, one, args + " --threads 1 --chunk 3")).status, 0);
    EXPECT_EQ(treeDifference(out, one), "");
    const std::string shards = out + "-shards";
    for (const char* k : {"0/2", "1/2"})
      ASSERT_EQ(hs_test::runCli(run(poses, cam, shards, args + " --shard " + k)).status, 0);
    ASSERT_EQ(hs_test::runCli("merge " + shards).status, 0);
    EXPECT_EQ(treeDifference(out, shards), "");
  }
}

TEST(SensorRuns, ABackgroundFileIsItsRuleWithItsRanges) {
  TempDir dir;
  const std::string poses = posesHead(dir, 6), cam = nearCamera(dir);
  // A file with the wall's own ranges: the same maps as --background wall.
  const std::string same = dir / "same.json", far = dir / "far.json";
  hs_test::writeBytes(same, R"({"name": "my-wall", "rule": "wall", "gap_mm": [50, 400],
    "tilt_deg": [0, 30]})");
  ASSERT_EQ(
      hs_test::runCli(run(poses, cam, dir / "builtin", "--sensor nguyen --background wall")).status,
      0);
  ASSERT_EQ(
      hs_test::runCli(run(poses, cam, dir / "file", "--sensor nguyen --background " + same)).status,
      0);
  EXPECT_EQ(treeDifference(dir / "builtin/maps", dir / "file/maps"), "");
  const nlohmann::json ds = nlohmann::json::parse(hs_test::readBytes(dir / "file/dataset.json"));
  EXPECT_EQ(ds["background"]["kind"], "wall");
  EXPECT_EQ(ds["background"]["file"]["name"], "my-wall");
  EXPECT_EQ(ds["background"]["file"]["gap_mm"], nlohmann::json::parse("[50.0, 400.0]"));
  // Its own ranges, measured in the manifest's planes: every view's wall 600-700 mm behind the
  // hand's nearest depth along the normal, so farther than the hand's farthest pixel.
  hs_test::writeBytes(far, R"({"name": "far", "rule": "wall", "gap_mm": [600, 700],
    "tilt_deg": [0, 5]})");
  ASSERT_EQ(hs_test::runCli(run(poses, cam, dir / "far", "--background " + far)).status, 0);
  for (const nlohmann::json& r : hs_test::readManifestRecords(dir / "far")) {
    const nlohmann::json& b = r["views"][0]["background"];
    EXPECT_EQ(b["kind"], "wall");
    EXPECT_LE(double(b["offset_mm"]), -600 - 300); // the hand is ~300+ mm from the camera
    EXPECT_GE(-double(b["normal"][2]), std::cos(5.0 * M_PI / 180) - 1e-12);
  }
  // A changed file is another run: a resume with it is refused.
  hs_test::writeBytes(same, R"({"name": "my-wall", "rule": "wall", "gap_mm": [50, 410],
    "tilt_deg": [0, 30]})");
  const hs_test::CliRun again = hs_test::runCli(
      run(poses, cam, dir / "file", "--sensor nguyen --resume --background " + same));
  EXPECT_NE(again.status, 0) << again.output;
  // A bad file: refused before anything is written, naming the file and key.
  hs_test::writeBytes(same, R"({"name": "my-wall", "rule": "wall", "gap_mm": [50, 40]})");
  const hs_test::CliRun bad = hs_test::runCli(run(poses, cam, dir / "bad", "--background " + same));
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find(same + ": gap_mm: expected [lo, hi]"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(dir / "bad"));
}

TEST(SensorRuns, ResumeRefusesAnotherSensor) {
  TempDir dir;
  const std::string poses = posesHead(dir, 4), cam = nearCamera(dir);
  ASSERT_EQ(hs_test::runCli(run(poses, cam, dir / "out", "--sensor nguyen")).status, 0);
  const hs_test::CliRun again =
      hs_test::runCli(run(poses, cam, dir / "out", "--sensor kinect-azure --resume"));
  EXPECT_NE(again.status, 0);
  EXPECT_NE(again.output.find("sensor"), std::string::npos) << again.output;
}

TEST(SensorRuns, BadSensorsAreRefusedBeforeAnythingIsWritten) {
  TempDir dir;
  const std::string poses = posesHead(dir, 2), cam = nearCamera(dir);
  hs_test::CliRun r = hs_test::runCli(run(poses, cam, dir / "a", "--sensor kinect-v9"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("unknown sensor 'kinect-v9'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("realsense-d435"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "a"));
  hs_test::writeBytes(dir / "bad.json",
                      R"({"name": "x", "range_mm": [0, 1000], "axial": {"base_mm": -1,
      "quadratic_mm": 0, "quadratic_centre_m": 0, "linear_mm_per_m": 0, "knee_mm": 0,
      "angle_mm": 0}})");
  r = hs_test::runCli(run(poses, cam, dir / "b", "--sensor " + dir / "bad.json"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("bad.json"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("axial.base_mm"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "b"));
  r = hs_test::runCli(run(poses, cam, dir / "c", "--sensor " + dir / "missing.json"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("missing.json"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "c"));
}

} // namespace
