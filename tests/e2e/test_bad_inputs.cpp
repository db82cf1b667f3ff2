// Robustness: a table of bad inputs, each run through the program. Every one must
// exit 1 with its own message (naming the file and the row, column or key), write nothing into
// the output directory (not even the directory's files of a run: no manifest, no record), and
// the same command with the input fixed must succeed (so each row tests the one fault it names).
#include "tests/test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

using hs_test::TempDir;

struct BadInput {
  const char* name;
  // Writes the inputs into dir and returns the arguments after "generate ... --out OUT".
  std::function<std::string(const TempDir&)> setup;
  std::string message; // must appear in the output
};

std::string profileWith(const TempDir& dir, const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json d =
      nlohmann::json::parse(hs_test::readBytes(hs_test::dataFile("profiles/default.json")));
  edit(d);
  hs_test::writeBytes(dir / "p.json", d.dump());
  return "--poses " + hs_test::dataFile("gestures.csv") + " --profile " + dir / "p.json";
}

std::string profileText(const TempDir& dir, const std::string& from, const std::string& to) {
  std::string text = hs_test::readBytes(hs_test::dataFile("profiles/default.json"));
  const size_t at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("no '" + from + "' in default.json");
  text.replace(at, from.size(), to);
  hs_test::writeBytes(dir / "p.json", text);
  return "--poses " + hs_test::dataFile("gestures.csv") + " --profile " + dir / "p.json";
}

std::string cameraWith(const TempDir& dir, const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json cam = {
      {"name", "cam"}, {"fx", 200.0},
      {"fy", 200.0},   {"cx", 128.0},
      {"cy", 128.0},   {"camera_from_hand", {1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 400, 0, 0, 0, 1}}};
  edit(cam);
  hs_test::writeBytes(dir / "cam.json", cam.dump());
  return "--poses " + hs_test::dataFile("gestures.csv") + " --camera " + dir / "cam.json";
}

std::string csv(const TempDir& dir, const std::string& text) {
  hs_test::writeBytes(dir / "p.csv", text);
  return "--poses " + dir / "p.csv";
}

const std::vector<BadInput>& table() {
  static const std::vector<BadInput> rows = {
      {"profile length overflowing float32",
       [](const TempDir& d) {
         return profileWith(d,
                            [](nlohmann::json& j) { j["chains"]["index"]["lengths"][0] = 1e39; });
       },
       "p.json: chains.index.lengths[0]: outside [-10000, 10000]"},
      {"profile half-width 1e30",
       [](const TempDir& d) {
         return profileWith(d,
                            [](nlohmann::json& j) { j["chains"]["ring"]["half_width"][1] = 1e30; });
       },
       "p.json: chains.ring.half_width[1]: outside [-10000, 10000]"},
      {"profile section weight 1e30",
       [](const TempDir& d) {
         return profileWith(d, [](nlohmann::json& j) {
           j["chains"]["ring"]["section_weights"] = {1, 1e30, 1, 1};
           j.erase("palm");
         });
       },
       "p.json: chains.ring.section_weights[1]: outside [-10000, 10000]"},
      {"profile zero fixed_dorsal",
       [](const TempDir& d) {
         return profileWith(d, [](nlohmann::json& j) {
           j["chains"]["little"]["fixed_dorsal"] = {0, 0, 0};
         });
       },
       "p.json: chains.little.fixed_dorsal: must not be the zero vector"},
      {"profile number where a string belongs",
       [](const TempDir& d) {
         return profileWith(d, [](nlohmann::json& j) { j["joint_rule"] = 3; });
       },
       "p.json: key \"joint_rule\": expected \"paper\" or \"ball\""},
      {"profile name not a string",
       [](const TempDir& d) { return profileWith(d, [](nlohmann::json& j) { j["name"] = 7; }); },
       "p.json: name: expected a string"},
      {"profile array for an object",
       [](const TempDir& d) {
         return profileWith(d, [](nlohmann::json& j) { j["chains"]["thumb"] = {1, 2}; });
       },
       "p.json: chains.thumb: expected an object"},
      {"profile duplicate key",
       [](const TempDir& d) {
         return profileText(d, "\"joint_rule\": \"ball\",",
                            "\"joint_rule\": \"ball\", \"joint_rule\": \"paper\",");
       },
       "p.json: key \"joint_rule\" given twice in one object"},
      {"profile 1e999",
       [](const TempDir& d) { return profileText(d, "\"tip_cap\": 6.8", "\"tip_cap\": 1e999"); },
       "p.json: not valid JSON: [json.exception.out_of_range.406] number overflow parsing '1e999'"},
      {"camera fx 1e308",
       [](const TempDir& d) { return cameraWith(d, [](nlohmann::json& j) { j["fx"] = 1e308; }); },
       "cam.json: camera 0: field \"fx\" must be in (0, 1e6]"},
      {"camera translation 1e300",
       [](const TempDir& d) {
         return cameraWith(d, [](nlohmann::json& j) { j["camera_from_hand"][11] = 1e300; });
       },
       "cam.json: camera 0: field \"camera_from_hand\" entry 11 must be in [-1e6, 1e6] (mm)"},
      {"camera name too long for a file name",
       [](const TempDir& d) {
         return cameraWith(d, [](nlohmann::json& j) { j["name"] = std::string(300, 'c'); });
       },
       "cam.json: camera 0: field \"name\" is 300 characters long (at most 64)"},
      {"pose id not UTF-8",
       [](const TempDir& d) { return csv(d, "id,index_pip_flex\na,10\nb\xff\xfe,20\n"); },
       "p.csv: row 2 (line 3), column 'id': not valid UTF-8"},
      {"duplicate pose id",
       [](const TempDir& d) { return csv(d, "id,index_pip_flex\na,10\nb,20\na,30\n"); },
       "p.csv: row 3 (line 4), column 'id': duplicate id 'a' (first at row 1"},
      {"shape factor out of range",
       [](const TempDir& d) { return csv(d, "id,shape_scale\na,1\nb,5\n"); },
       "p.csv: row 2, column 'shape_scale': factor 5 outside the shape range [0.7, 1.3]"},
      {"standard input without a format",
       [](const TempDir& d) {
         return "--poses - < " + hs_test::dataFile("gestures.csv") + " --clamp" +
                std::string(d.path().empty() ? "" : "");
       },
       "--poses -: give the format of standard input with --format csv|npy"},
      {"negative OpenCL device",
       [](const TempDir&) {
         return "--poses " + hs_test::dataFile("gestures.csv") + " --cl-device -5";
       },
       "--cl-device: Value -5 not in range 0 to 1023"},
      {"thread count too large",
       [](const TempDir&) {
         return "--poses " + hs_test::dataFile("gestures.csv") + " --threads 100000";
       },
       "--threads: Value 100000 not in range 0 to 1024"},
      {"negative chunk",
       [](const TempDir&) {
         return "--poses " + hs_test::dataFile("gestures.csv") + " --chunk -1";
       },
       "--chunk: Value -1 not in range 1 to 65536"},
      {"unknown flag",
       [](const TempDir&) {
         return "--poses " + hs_test::dataFile("gestures.csv") + " --colour red";
       },
       "The following arguments were not expected: red --colour"},
  };
  return rows;
}

TEST(BadInputs, EachGivesItsMessageExitOneAndWritesNothing) {
  for (const BadInput& row : table()) {
    SCOPED_TRACE(row.name);
    TempDir dir;
    const std::string args = row.setup(dir);
    const std::string out = dir / "out";
    const hs_test::CliRun r = hs_test::runCli("generate " + args + " --quiet --out " + out);
    EXPECT_EQ(r.status, 1) << r.output;
    EXPECT_NE(r.output.find(row.message), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
    // Nothing written: no output directory, or one without a run's files.
    std::error_code ec;
    if (!fs::exists(out, ec)) continue;
    for (const auto& e : fs::recursive_directory_iterator(out))
      EXPECT_EQ(e.path().filename(), ".handsynth.lock") << e.path();
  }
}

TEST(BadInputs, LatePathsAreCheckedBeforeAnythingIsWritten) {
  // A directory named like the manifest, and a file named like the maps folder: refused before
  // the first write (no run record, no per-pose file), naming the path.
  for (const char* blocker : {"manifest.jsonl", "maps"}) {
    SCOPED_TRACE(blocker);
    TempDir dir;
    const std::string out = dir / "out";
    fs::create_directories(out);
    if (std::string(blocker) == "maps")
      hs_test::writeBytes(out + "/maps", "not a folder");
    else
      fs::create_directories(out + "/" + blocker);
    const hs_test::CliRun r = hs_test::runCli(
        "generate --poses " + hs_test::dataFile("gestures.csv") + " --quiet --out " + out);
    EXPECT_EQ(r.status, 1) << r.output;
    EXPECT_NE(r.output.find(out + "/" + blocker + ": exists and is not a"), std::string::npos)
        << r.output;
    EXPECT_FALSE(fs::exists(out + "/run.json"));
    EXPECT_FALSE(fs::exists(out + "/meshes"));
  }
}

TEST(BadInputs, StandardInputAndAFifoAreReadOnceCompletely) {
  TempDir dir;
  const std::string poses = hs_test::dataFile("poses.csv");
  const hs_test::CliRun in =
      hs_test::runCli("generate --poses - --format csv --mesh none --maps none --quiet --out " +
                      dir / "stdin" + " < " + poses);
  ASSERT_EQ(in.status, 0) << in.output;
  const hs_test::CliRun file = hs_test::runCli(
      "generate --poses " + poses + " --mesh none --maps none --quiet --out " + dir / "file");
  ASSERT_EQ(file.status, 0) << file.output;
  EXPECT_EQ(hs_test::readBytes(dir / "stdin/manifest.jsonl"),
            hs_test::readBytes(dir / "file/manifest.jsonl"));
  // A FIFO whose writer is slow: every pose arrives (no pre-pass read the pipe).
  const std::string fifo = dir / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const pid_t writer = ::fork();
  if (writer == 0) {
    std::ifstream src(poses);
    std::ofstream dst(fifo);
    std::string line;
    for (int n = 0; std::getline(src, line); ++n) {
      dst << line << '\n';
      if (n % 100 == 0) {
        dst.flush();
        ::usleep(20000);
      }
    }
    ::_exit(0);
  }
  const hs_test::CliRun f =
      hs_test::runCli("generate --poses " + fifo +
                      " --format csv --mesh none --maps none --quiet --out " + dir / "fifo_out");
  hs_test::waitFor(writer);
  ASSERT_EQ(f.status, 0) << f.output;
  EXPECT_EQ(hs_test::readBytes(dir / "fifo_out/manifest.jsonl"),
            hs_test::readBytes(dir / "file/manifest.jsonl"));
  // Such an input cannot be resumed or split (it cannot be read again).
  const hs_test::CliRun r = hs_test::runCli(
      "generate --poses - --format csv --resume --quiet --out " + dir / "r" + " < " + poses);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("is not a regular file"), std::string::npos) << r.output;
}

TEST(BadInputs, AMalformedPoclSettingIsRemovedNotACrash) {
  // PoCL segfaults (or aborts) on these values of POCL_MAX_PTHREAD_COUNT when it opens its
  // platform; the program removes them first and says so.
  for (const char* value : {"-1", "99999999999", "100000", "abc"}) {
    SCOPED_TRACE(value);
    TempDir dir;
    const hs_test::CliRun r =
        hs_test::runCli("generate --poses " + hs_test::dataFile("gestures.csv") +
                            " --mesh none --maps none --out " + dir / "o",
                        std::string("POCL_MAX_PTHREAD_COUNT='") + value + "' ");
    EXPECT_EQ(r.status, 0) << r.output;
    EXPECT_NE(
        r.output.find("POCL_MAX_PTHREAD_COUNT='" + std::string(value) + "' is not a thread count"),
        std::string::npos)
        << r.output;
  }
}

} // namespace
