// End-to-end tests of the handsynth binary: file counts, manifest, control-net JSON, bad input
// (clear message, non-zero exit, nothing written), determinism across thread counts.
#include "host/eval/cl_evaluator.h"
#include "host/eval/evaluator_factory.h"
#include "host/eval/posed_mesh.h"
#include "host/io/mesh_io.h"
#include "host/io/png.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/util/npy.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

using hs_test::readBytes;
using hs_test::TempDir;

using RunResult = hs_test::CliRun;

// Runs the binary with `env` ("NAME=value " pairs, may be empty) in front of it.
RunResult run_env(const std::string& env, const std::string& args) {
  return hs_test::runCli(args, env);
}

RunResult run(const std::string& args) {
  return hs_test::runCli(args);
}

std::string data(const std::string& name) {
  return hs_test::dataFile(name);
}

size_t countFiles(const std::string& dir, const std::string& ext) {
  if (!fs::exists(dir)) return 0;
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.path().extension() == ext;
  return n;
}

std::vector<std::string> lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

size_t dataRows(const std::string& csv) {
  return lines(csv).size() - 1;
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

TEST(Cli, GesturesProduceOneMeshAndControlNetPerPose) {
  TempDir tmp;
  RunResult r =
      run("generate --poses " + data("gestures.csv") + " --out " + tmp.path() + " --controlnets");
  ASSERT_EQ(r.status, 0) << r.output;
  size_t rows = dataRows(data("gestures.csv"));
  EXPECT_GE(rows, 10u);
  EXPECT_EQ(countFiles(tmp / "meshes", ".ply"), rows);
  EXPECT_EQ(countFiles(tmp / "controlnets", ".json"), rows);
  std::vector<std::string> manifest = lines(tmp / "manifest.jsonl");
  ASSERT_EQ(manifest.size(), rows);
  nlohmann::json first = nlohmann::json::parse(manifest[0]);
  EXPECT_EQ(first["index"], 0);
  EXPECT_EQ(first["id"], "open");
  EXPECT_EQ(first["files"]["mesh"], "meshes/000000.ply");
  EXPECT_EQ(first["dofs"].size(), size_t(hs::kNumDofs));
  // Every file the manifest names exists; nothing temporary is left behind.
  for (const std::string& line : manifest) {
    nlohmann::json rec = nlohmann::json::parse(line);
    for (auto& [key, value] : rec["files"].items())
      EXPECT_TRUE(fs::exists(tmp / value.get<std::string>())) << key;
    ASSERT_EQ(rec["views"].size(), 1u);
    EXPECT_TRUE(fs::exists(tmp / rec["views"][0]["file"].get<std::string>()));
    EXPECT_EQ(rec["keypoints_hand"].size(), 21u);
  }
  for (const auto& e : fs::recursive_directory_iterator(tmp.path()))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(Cli, MainCommandPoseFileGivesBatchedNpy) {
  TempDir tmp;
  RunResult r =
      run("generate --poses " + data("poses.csv") + " --out " + tmp.path() + " --mesh npy");
  ASSERT_EQ(r.status, 0) << r.output;
  size_t rows = dataRows(data("poses.csv"));
  EXPECT_GE(rows, 1000u);
  EXPECT_EQ(lines(tmp / "manifest.jsonl").size(), rows);
  hs::Topology topo = hs_test::defaultTopology(hs::kDefaultTess);
  hs::NpyArray v = hs::readNpy(tmp / "vertices.npy");
  EXPECT_EQ(v.shape, (std::vector<size_t>{rows, topo.vertex_count, 3}));
  hs::NpyArray n = hs::readNpy(tmp / "normals.npy");
  EXPECT_EQ(n.shape, v.shape);
  hs::NpyArray f = hs::readNpy(tmp / "faces.npy");
  EXPECT_EQ(f.type, hs::NpyType::kInt32);
  EXPECT_EQ(f.shape, (std::vector<size_t>{topo.triangle_count, 3}));
  // 4 npy files + the manifest + the dataset record (dataset.json) + the run record (run.json)
  // + the lock (.handsynth.lock, empty after the run) + maps/ with one EXR per pose (default
  // camera "back").
  size_t entries = 0;
  for (auto it = fs::directory_iterator(tmp.path()); it != fs::directory_iterator(); ++it)
    ++entries;
  EXPECT_EQ(entries, 9u);
  EXPECT_TRUE(fs::exists(tmp / "dataset.json"));
  EXPECT_TRUE(fs::exists(tmp / "run.json"));
  EXPECT_EQ(fs::file_size(tmp / ".handsynth.lock"), 0u);
  EXPECT_EQ(countFiles(tmp / "maps", ".exr"), rows);
}

TEST(Cli, PlyMatchesLibraryEvaluationAndControlNetJson) {
  TempDir tmp;
  ASSERT_EQ(run("generate --poses " + data("gestures.csv") + " --out " + tmp.path() +
                " --controlnets --tess 6")
                .status,
            0);
  hs::HandProfile prof = hs::loadProfile("default");
  hs::Topology topo = hs::buildTopology(6, prof.rig);
  // Gesture row 2 ("point") from the CSV, evaluated through the library.
  std::vector<std::string> csv = lines(data("gestures.csv"));
  std::stringstream header(csv[0]), row(csv[3]);
  std::vector<float> pose(prof.rest.begin(), prof.rest.end());
  std::string name, field;
  std::vector<std::string> names;
  while (std::getline(header, name, ',')) names.push_back(name);
  for (size_t k = 0; std::getline(row, field, ','); ++k)
    if (names[k] != "id") pose[size_t(hs::findDof(names[k]))] = std::stof(field);
  const hs::PosedBatch hand = hs::posedMesh(prof, topo, pose.data());
  const std::vector<float>&pos = hand.positions, &nrm = hand.normals, &ctrl = hand.ctrl,
        &joints = hand.joints;
  float dof[HS_NUM_DOFS];
  hs::poseToKernelUnits(dof, pose.data());

  hs::MeshData mesh = hs::readPly(tmp / "meshes/000002.ply");
  EXPECT_EQ(mesh.positions, pos);
  EXPECT_EQ(mesh.normals, nrm);
  EXPECT_EQ(mesh.indices, topo.indices);
  EXPECT_EQ(mesh.part_ids, topo.part_ids);

  nlohmann::json cn = nlohmann::json::parse(readBytes(tmp / "controlnets/000002.json"));
  ASSERT_EQ(cn["joints"].size(), 21u);
  for (int j = 0; j < 21; ++j)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(cn["joints"][j][k].get<float>(), joints[j * 3 + k]);
  ASSERT_EQ(cn["patches"].size(), topo.patches.size());
  for (size_t p = 0; p < topo.patches.size(); ++p) {
    const auto& patch = cn["patches"][p];
    EXPECT_EQ(patch["bone"], topo.patches[p].bone);
    EXPECT_EQ(patch["side"], topo.patches[p].side);
    EXPECT_EQ(patch["from"], topo.patches[p].from);
    EXPECT_EQ(patch["to"], topo.patches[p].to);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        for (int k = 0; k < 4; ++k)
          EXPECT_EQ(patch["points"][i][j][k].get<float>(),
                    ctrl[((size_t(topo.patches[p].slot) * 16) + i * 4 + j) * 4 + k]);
    // e = d x n, unit, orthogonal.
    auto v = [&](const char* key) {
      return std::array<double, 3>{patch["frame"][key][0], patch["frame"][key][1],
                                   patch["frame"][key][2]};
    };
    auto d = v("d"), e = v("e"), n = v("n");
    EXPECT_NEAR(d[1] * n[2] - d[2] * n[1], e[0], 1e-5);
    EXPECT_NEAR(d[2] * n[0] - d[0] * n[2], e[1], 1e-5);
    EXPECT_NEAR(d[0] * n[1] - d[1] * n[0], e[2], 1e-5);
  }
}

TEST(Cli, SameBytesWhateverTheThreadCount) {
  TempDir a, b;
  ASSERT_EQ(run("generate --poses " + data("gestures.csv") + " --out " + a.path() +
                " --threads 1 --controlnets")
                .status,
            0);
  ASSERT_EQ(run("generate --poses " + data("gestures.csv") + " --out " + b.path() +
                " --threads 2 --controlnets")
                .status,
            0);
  for (const auto& e : fs::recursive_directory_iterator(a.path())) {
    if (!e.is_regular_file()) continue;
    std::string rel = fs::relative(e.path(), a.path()).string();
    EXPECT_EQ(readBytes(e.path().string()), readBytes(b / rel)) << rel;
  }
}

struct BadCase {
  const char* name;
  std::string csv;
  std::vector<std::string> expect_in_message;
};

class CliBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(CliBadInput, ClearErrorNonZeroExitNothingWritten) {
  TempDir tmp;
  const BadCase& c = GetParam();
  std::string poses = tmp / "bad.csv";
  writeText(poses, c.csv);
  std::string out = tmp / "out";
  RunResult r = run("generate --poses " + poses + " --out " + out);
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("bad.csv"), std::string::npos) << r.output;
  for (const std::string& s : c.expect_in_message)
    EXPECT_NE(r.output.find(s), std::string::npos) << "missing '" << s << "' in: " << r.output;
  EXPECT_FALSE(fs::exists(out)) << "output written despite the error";
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CliBadInput,
    ::testing::Values(
        BadCase{"unknown_column", "id,index_mcp_flex,bogus\na,1,2\n", {"bogus"}},
        BadCase{"non_numeric",
                "index_mcp_flex,ring_pip_flex\n1,2\n3,abc\n",
                {"row 2", "ring_pip_flex"}},
        BadCase{"nan", "index_mcp_flex,ring_pip_flex\n1,nan\n", {"row 1", "ring_pip_flex"}},
        BadCase{"wrong_count", "index_mcp_flex,ring_pip_flex\n1,2\n3\n", {"row 2"}},
        BadCase{"out_of_range",
                "index_mcp_flex,ring_pip_flex\n1,2\n3,4\n500,1\n",
                {"row 3", "index_mcp_flex", "--clamp"}},
        BadCase{"shape_out_of_range",
                "index_mcp_flex,shape_scale\n1,1\n3,1.5\n",
                {"row 2", "shape_scale", "outside the shape range", "(use --clamp to clamp)"}}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return std::string(info.param.name); });

TEST(Cli, ClampCountsAndSucceeds) {
  TempDir tmp;
  std::string poses = tmp / "p.csv";
  writeText(poses, "index_mcp_flex,ring_pip_flex\n500,1\n3,-400\n4,5\n");
  RunResult r = run("generate --poses " + poses + " --out " + (tmp / "out") + " --clamp");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("clamped 2 values"), std::string::npos) << r.output;
  EXPECT_EQ(countFiles(tmp / "out/meshes", ".ply"), 3u);
}

TEST(Cli, BadOptionsAndPaths) {
  TempDir tmp;
  RunResult r = run("generate --poses " + (tmp / "missing.csv") + " --out " + (tmp / "o"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("missing.csv"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(tmp / "o"));

  r = run("generate --poses " + data("gestures.csv") + " --out " + (tmp / "o") +
          " --profile nosuchprofile");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("nosuchprofile"), std::string::npos) << r.output;

  r = run("generate --poses " + data("gestures.csv") + " --out " + (tmp / "o") + " --mesh stl");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("stl"), std::string::npos) << r.output;

  // --maps: a comma list of known formats, each once, or none alone.
  for (const char* maps : {"exr,foo", "exrs", "exr,exr", "none,exr", "exr,"}) {
    r = run("generate --poses " + data("gestures.csv") + " --out " + (tmp / "o") + " --maps " +
            maps);
    EXPECT_EQ(r.status, 1) << maps;
    EXPECT_NE(r.output.find("map format"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(tmp / "o")) << maps;
  }

  r = run("generate --poses " + data("gestures.csv") + " --out " + (tmp / "o") + " --tess 0");
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("--tess"), std::string::npos) << r.output;

  // Output under a regular file cannot be created.
  writeText(tmp / "afile", "x");
  r = run("generate --poses " + data("gestures.csv") + " --out " + (tmp / "afile/sub"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("afile"), std::string::npos) << r.output;
}

TEST(Cli, DofsAndInfo) {
  RunResult r = run("dofs");
  ASSERT_EQ(r.status, 0);
  for (const auto& d : hs::dofTable()) EXPECT_NE(r.output.find(d.name), std::string::npos);
  // The default profile's coupled limits, one line each with its points; none for the paper.
  EXPECT_NE(r.output.find("# coupled limits"), std::string::npos) << r.output;
  const hs::HandProfile prof = hs::loadProfile("default");
  ASSERT_FALSE(prof.coupled.empty());
  for (const hs::CoupledLimit& c : prof.coupled) {
    std::string line = std::string(hs::dofTable()[size_t(c.dof)].name);
    line.resize(18, ' ');
    line = "#   " + line + " max by " + hs::dofTable()[size_t(c.by)].name + ":";
    char point[64];
    for (const auto& [x, y] : c.points) {
      std::snprintf(point, sizeof point, " (%g, %g)", double(x), double(y));
      line += point;
    }
    EXPECT_NE(r.output.find(line + "\n"), std::string::npos) << line << "\n" << r.output;
  }
  r = run("dofs --profile paper");
  ASSERT_EQ(r.status, 0);
  EXPECT_EQ(r.output.find("coupled"), std::string::npos) << r.output;
  r = run("info --tess 8");
  ASSERT_EQ(r.status, 0);
  hs::Topology topo = hs_test::defaultTopology(8);
  EXPECT_NE(r.output.find("vertices " + std::to_string(topo.vertex_count)), std::string::npos);
  EXPECT_NE(r.output.find("faces    " + std::to_string(topo.triangle_count)), std::string::npos);
  for (const std::string& part : hs::partNames()) EXPECT_NE(r.output.find(part), std::string::npos);
}

} // namespace

namespace {

// OpenCL fallback rules, through the binary. An empty ICD vendor directory hides every
// OpenCL platform from the loader.
TEST(CliBackend, AutoFallsBackToTbbWithOneLineNotice) {
  TempDir tmp;
  fs::create_directories(tmp / "no_vendors");
  std::string env = "OCL_ICD_VENDORS=" + (tmp / "no_vendors") + " ";
  std::string cmd = "generate --poses " + data("gestures.csv") + " --controlnets --out ";
  RunResult fallback = run_env(env, cmd + (tmp / "auto"));
  ASSERT_EQ(fallback.status, 0) << fallback.output;
  EXPECT_NE(fallback.output.find("back end: oneTBB (OpenCL unavailable: "), std::string::npos)
      << fallback.output;
  RunResult tbb = run_env("", cmd + (tmp / "tbb") + " --backend tbb");
  ASSERT_EQ(tbb.status, 0) << tbb.output;
  for (const auto& e : fs::recursive_directory_iterator(tmp / "tbb")) {
    if (!e.is_regular_file()) continue;
    std::string rel = fs::relative(e.path(), tmp / "tbb").string();
    EXPECT_EQ(readBytes(e.path().string()), readBytes(tmp / ("auto/" + rel))) << rel;
  }

  RunResult forced = run_env(env, cmd + (tmp / "forced") + " --backend opencl");
  EXPECT_NE(forced.status, 0);
  // Without OpenCL in the build, the reason is that, not the missing platform.
  const std::string why = hs::openClBuiltIn() ? "OpenCL: no platform"
                                              : "OpenCL: this handsynth was built without OpenCL";
  EXPECT_NE(forced.output.find("OpenCL back end requested but unusable: " + why), std::string::npos)
      << forced.output;
  EXPECT_FALSE(fs::exists(tmp / "forced"));
}

TEST(CliBackend, OpenClOutputAgreesWithTbb) {
  SKIP_WITHOUT_OPENCL();
  TempDir tmp;
  std::string cmd = "generate --poses " + data("gestures.csv") + " --tess 16 --out ";
  ASSERT_EQ(run_env("", cmd + (tmp / "cl") + " --backend opencl").status, 0);
  ASSERT_EQ(run_env("", cmd + (tmp / "tbb") + " --backend tbb").status, 0);
  for (int i = 0; i < 13; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "meshes/%06d.ply", i);
    hs::MeshData a = hs::readPly(tmp / ("cl/" + std::string(name)));
    hs::MeshData b = hs::readPly(tmp / ("tbb/" + std::string(name)));
    ASSERT_EQ(a.positions.size(), b.positions.size());
    EXPECT_EQ(a.indices, b.indices);
    EXPECT_EQ(a.part_ids, b.part_ids);
    for (size_t k = 0; k < a.positions.size(); ++k) {
      EXPECT_NEAR(a.positions[k], b.positions[k], 1e-3) << name << " " << k;
      EXPECT_NEAR(a.normals[k], b.normals[k], 1e-4) << name << " " << k;
    }
  }
  RunResult bad = run_env("", cmd + (tmp / "bad") + " --backend opencl --cl-device 42");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("no device 42"), std::string::npos) << bad.output;
}

TEST(CliBackend, DevicesCommand) {
  RunResult r = run_env("", "devices");
  ASSERT_EQ(r.status, 0) << r.output;
  if (!hs::openClBuiltIn())
    EXPECT_NE(r.output.find("built without OpenCL"), std::string::npos) << r.output;
  else if (hs::listClDevices().empty())
    EXPECT_NE(r.output.find("no OpenCL platform"), std::string::npos) << r.output;
  else
    EXPECT_NE(r.output.find("<- auto"), std::string::npos) << r.output;
}

} // namespace

namespace {

// PoCL's on-disk kernel cache: the second run with the same tessellation compiles nothing new.
TEST(CliBackend, SecondRunReusesPoclKernelCache) {
  SKIP_WITHOUT_OPENCL();
  TempDir tmp;
  fs::create_directories(tmp / "cache");
  std::string env = "POCL_CACHE_DIR=" + (tmp / "cache") + " ";
#if defined(__SANITIZE_ADDRESS__)
  // LeakSanitizer's stop-the-world tracer can crash (its own fatal error, "Tracer caught signal
  // 11", not a leak report) at the exit of a process that has just compiled the PoCL program
  // into a fresh cache, which only this test's first run does. The leak check of OpenCL runs is
  // left to the other tests' children; this test is about the cache.
  const char* asan = std::getenv("ASAN_OPTIONS");
  env += "ASAN_OPTIONS=" + std::string(asan ? asan : "") + ":detect_leaks=0 ";
#endif
  auto snapshot = [&] {
    std::vector<std::string> files;
    for (const auto& e : fs::recursive_directory_iterator(tmp / "cache"))
      // PoCL leaves an empty tempfile_* behind on every run; compiled kernels are *.so / *.bc.
      if (e.is_regular_file() && e.path().filename().string().rfind("tempfile_", 0) != 0)
        files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    return files;
  };
  std::string cmd =
      "generate --poses " + data("gestures.csv") + " --backend opencl --tess 5 --out ";
  const RunResult first_run = run_env(env, cmd + (tmp / "a"));
  ASSERT_EQ(first_run.status, 0) << first_run.output;
  std::vector<std::string> first = snapshot();
  EXPECT_FALSE(first.empty()) << "PoCL wrote nothing to its cache";
  // A different batch size (one pose) must not need another compiled kernel either.
  writeText(tmp / "one.csv", "index_mcp_flex\n10\n");
  ASSERT_EQ(run_env(env, "generate --poses " + (tmp / "one.csv") +
                             " --backend opencl --tess 5 --out " + (tmp / "b"))
                .status,
            0);
  EXPECT_EQ(snapshot(), first) << "the second run compiled the program again";
}

} // namespace

namespace {

std::vector<std::string> filesUnder(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(fs::relative(e.path(), dir).string());
  std::sort(out.begin(), out.end());
  return out;
}

// Streaming pipeline: the same bytes and manifest whatever the thread count and chunk size
// (1, 7 and 64: 7 does not divide the 13 gestures).
TEST(CliStream, SameBytesForThreadsAndChunkSizes) {
  TempDir tmp;
  std::string base = "generate --poses " + data("gestures.csv") +
                     " --controlnets --camera back,tips --quiet --out ";
  ASSERT_EQ(run(base + (tmp / "ref") + " --threads 1 --chunk 1").status, 0);
  std::vector<std::string> ref_files = filesUnder(tmp / "ref");
  ASSERT_FALSE(ref_files.empty());
  for (const char* threads : {"1", "2"})
    for (const char* chunk : {"1", "7", "64"}) {
      std::string dir = tmp / (std::string("t") + threads + "_c" + chunk);
      ASSERT_EQ(run(base + dir + " --threads " + threads + " --chunk " + chunk).status, 0);
      ASSERT_EQ(filesUnder(dir), ref_files) << dir;
      for (const std::string& rel : ref_files)
        EXPECT_EQ(readBytes(tmp / ("ref/" + rel)), readBytes(dir + "/" + rel)) << dir << " " << rel;
    }
}

// A malformed row in the middle of a file larger than one chunk: the error names the row, the
// exit is non-zero, every pose of the chunks before it is complete and listed, no partial file.
TEST(CliStream, MalformedRowMidFileStopsCleanly) {
  TempDir tmp;
  std::string csv = "id,index_mcp_flex,middle_pip_flex\n";
  for (int r = 1; r <= 40; ++r)
    csv += "p" + std::to_string(r) + "," + std::to_string(r) + "," +
           (r == 23 ? std::string("oops") : std::to_string(r % 30)) + "\n";
  writeText(tmp / "poses.csv", csv);
  RunResult r =
      run("generate --poses " + (tmp / "poses.csv") + " --chunk 8 --out " + (tmp / "out"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("row 23"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("middle_pip_flex"), std::string::npos) << r.output;
  std::vector<std::string> manifest = lines(tmp / "out/manifest.jsonl");
  // Rows 1-16 form the two chunks before the bad one.
  ASSERT_EQ(manifest.size(), 16u);
  for (size_t i = 0; i < manifest.size(); ++i) {
    nlohmann::json rec = nlohmann::json::parse(manifest[i]);
    EXPECT_EQ(rec["index"], i);
    hs::MeshData mesh = hs::readPly(tmp / ("out/" + rec["files"]["mesh"].get<std::string>()));
    EXPECT_FALSE(mesh.positions.empty());
    EXPECT_TRUE(fs::exists(tmp / ("out/" + rec["views"][0]["file"].get<std::string>())));
  }
  EXPECT_EQ(countFiles(tmp / "out/meshes", ".ply"), 16u);
  EXPECT_EQ(countFiles(tmp / "out/maps", ".exr"), 16u);
  for (const std::string& rel : filesUnder(tmp / "out"))
    EXPECT_EQ(rel.find(".tmp"), std::string::npos) << rel;
}

} // namespace

namespace {

// `handsynth section`: a PNG of the requested size, one groove line per profile and plane;
// an unknown profile is bad input (exit 1) and writes nothing.
TEST(Cli, SectionWritesAPngAndReportsGrooves) {
  TempDir tmp;
  const std::string png = tmp / "section.png";
  RunResult r = run("section --out " + png + " --profile default --compare paper --z -20,-40");
  ASSERT_EQ(r.status, 0) << r.output;
  const hs::Rgb8Image img = hs::readPng(png);
  EXPECT_EQ(img.width, 600);
  EXPECT_EQ(img.height, 400);
  size_t lines = 0;
  for (size_t at = 0; (at = r.output.find("deepest groove", at)) != std::string::npos; ++at)
    ++lines;
  EXPECT_EQ(lines, 4u) << r.output;
  r = run("section --out " + std::string(tmp / "bad.png") + " --profile no_such_profile");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_FALSE(std::filesystem::exists(std::string(tmp / "bad.png")));
}

} // namespace
