// Flag values the command line refuses (cli/main.cpp): every integer flag of generate, sample
// and info takes decimal digits in its range only (no sign, blank, base prefix, fraction, or a
// value past its type: CLI11 alone wraps "-1" to 2^64 - 1 and clamps overflow), naming the
// flag and the value; malformed --weights lists and --shard values; a sequence with fewer than
// two gestures of positive weight; an unknown value of a flag with a fixed list of names is
// refused listing exactly the library's names. Each writes nothing.
#include "host/eval/evaluator_factory.h"
#include "host/io/exr_io.h"
#include "host/model/hand_side.h"
#include "host/poses/pose_source.h"
#include "host/poses/sampler.h"
#include "host/render/camera.h"
#include "host/render/keypoints.h"
#include "host/render/sampled_cameras.h"
#include "host/sinks/sinks.h"
#include "host/util/names.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

using hs_test::TempDir;

// Runs `args` (a handsynth command line, shell-quoted where needed) and expects exit 1, a
// message holding every one of `wanted`, and nothing written into `dir`.
void expectRefused(const TempDir& dir, const std::string& args,
                   const std::vector<std::string>& wanted) {
  SCOPED_TRACE(args);
  const hs_test::CliRun r = hs_test::runCli(args);
  EXPECT_EQ(r.status, 1) << r.output;
  for (const std::string& w : wanted) EXPECT_NE(r.output.find(w), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
  EXPECT_EQ(dir.entries(), std::vector<std::string>()) << r.output;
}

TEST(CliFlags, IntegerFlagsTakeDecimalDigitsInTheirRangeOnly) {
  TempDir dir;
  const std::string gestures = hs_test::dataFile("gestures.csv");
  const std::string sample = "sample --out " + dir / "s.csv";
  const std::string sampled = "generate --sample prior --out " + dir / "g";
  const std::string generate = "generate --poses " + gestures + " --out " + dir / "g";
  const struct {
    std::string command, flag, hi;
  } flags[] = {
      {sample, "--count", "1099511627776"},
      {sample, "--seed", "18446744073709551615"},
      {sample + " --mode sequence", "--frames", "100000"},
      {sample, "--attempts", "4096"},
      {sample, "--threads", "1024"},
      {sampled, "--count", "1099511627776"},
      {sampled, "--seed", "18446744073709551615"},
      {generate + " --views 2", "--camera-seed", "18446744073709551615"},
      {generate, "--views", "256"},
      {generate, "--tess", "64"},
      {generate, "--threads", "1024"},
      {generate, "--chunk", "65536"},
      {generate, "--cl-device", "1023"},
      {generate, "--exr-zip-level", "9"},
      {"info", "--tess", "64"},
  };
  for (const auto& f : flags) {
    // Negative, past the range (one more than its top, and past 2^64), not plain digits.
    const std::string above = f.hi == "18446744073709551615"
                                  ? "18446744073709551616"
                                  : std::to_string(std::stoull(f.hi) + 1);
    for (const std::string& value : {std::string("-1"), above, std::string("99999999999999999999")})
      expectRefused(dir, f.command + " " + f.flag + " " + value,
                    {f.flag + ": Value " + value + " not in range"});
    for (const char* value : {" 5", "+5", "5 ", "0x10", "1.5", "5e3", "", "-", "seven"})
      expectRefused(dir, f.command + " " + f.flag + " '" + value + "'",
                    {f.flag + ": Value '" + value + "' is not a whole number"});
  }
}

TEST(CliFlags, IntegersAreDecimalWithLeadingZerosAndTheFullSeedRange) {
  TempDir dir;
  // "010" is ten (CLI11 alone reads it as octal 8).
  const hs_test::CliRun info = hs_test::runCli("info --tess 010");
  ASSERT_EQ(info.status, 0) << info.output;
  EXPECT_NE(info.output.find("tessellation T = 10 (11 x 11"), std::string::npos) << info.output;
  auto sample = [&](const std::string& seed, const std::string& name) {
    const hs_test::CliRun r = hs_test::runCli("sample --mode uniform --count 4 --quiet --seed " +
                                              seed + " --out " + dir / name);
    EXPECT_EQ(r.status, 0) << r.output;
    return hs_test::readBytes(dir / name);
  };
  EXPECT_EQ(sample("010", "a.csv"), sample("10", "b.csv"));
  EXPECT_NE(sample("8", "c.csv"), sample("10", "d.csv"));
  sample("18446744073709551615", "top.csv");
  const nlohmann::json record = nlohmann::json::parse(hs_test::readBytes(dir / "top.csv.json"));
  EXPECT_EQ(record["sampler"]["seed"].get<uint64_t>(), 18446744073709551615ull);
}

TEST(CliFlags, MalformedWeightsAreRefusedNamingTheFlag) {
  TempDir dir;
  const std::string sample = "sample --mode gestures --out " + dir / "s.csv" + " --weights ";
  const struct {
    std::string weights, message;
  } cases[] = {
      {"fist:1,", "--weights: 'fist:1,': an empty entry"},
      {",fist:1", "--weights: ',fist:1': an empty entry"},
      {"fist:1,,open:1", "--weights: 'fist:1,,open:1': an empty entry"},
      {"", "--weights: empty"},
      {"fist:1,fist:2", "--weights: 'fist:1,fist:2': gesture 'fist' given twice"},
      {"fist:1,open:2,fist:1", "gesture 'fist' given twice"},
      {"fist: 1", "--weights: 'fist: 1': expected NAME:WEIGHT"},
      {"fist:1 ", "--weights: 'fist:1 ': expected NAME:WEIGHT"},
      {":1", "--weights: ':1': expected NAME:WEIGHT"},
  };
  for (const auto& c : cases) expectRefused(dir, sample + "'" + c.weights + "'", {c.message});
  expectRefused(dir, "generate --sample gestures --weights fist:1, --out " + dir / "g",
                {"--weights: 'fist:1,': an empty entry"});
}

TEST(CliFlags, ASequenceNeedsTwoGesturesOfPositiveWeight) {
  TempDir dir, data;
  // A gesture file of one gesture (the first row of the bundled one).
  const std::string all = hs_test::readBytes(hs_test::dataFile("gestures.csv"));
  size_t end = all.find('\n');
  end = all.find('\n', end + 1);
  hs_test::writeBytes(data / "one.csv", all.substr(0, end + 1));
  const std::string seq = " --mode sequence --frames 2 --count 4 --out " + dir / "s.csv";
  const std::string one = "one gesture of weight > 0 ('fist')";
  expectRefused(dir, "sample" + seq + " --weights fist:1", {"--weights: gives " + one});
  expectRefused(dir, "sample" + seq + " --weights fist:1,open:0", {"--weights: gives " + one});
  expectRefused(
      dir, "generate --sample sequence --frames 2 --count 4 --weights fist:3 --out " + dir / "g",
      {"--weights: gives " + one});
  const hs_test::CliRun first = hs_test::runCli("sample --mode sequence --frames 2 --count 2 "
                                                "--gestures " +
                                                data / "one.csv" + " --out " + dir / "x.csv");
  EXPECT_EQ(first.status, 1) << first.output;
  EXPECT_NE(first.output.find("--gestures: " + data / "one.csv" + " holds one gesture"),
            std::string::npos)
      << first.output;
  EXPECT_EQ(dir.entries(), std::vector<std::string>());
  // Two of positive weight: fine, and every sequence goes from one to the other.
  const hs_test::CliRun two =
      hs_test::runCli("sample --quiet --max-penetration 0" + seq + " --weights fist:1,open:1,ok:0");
  ASSERT_EQ(two.status, 0) << two.output;
  const std::string csv = hs_test::readBytes(dir / "s.csv");
  EXPECT_NE(csv.find("-fist-open,"), std::string::npos) << csv;
  EXPECT_EQ(csv.find("-fist-fist,"), std::string::npos) << csv;
  EXPECT_EQ(csv.find("-open-open,"), std::string::npos) << csv;
}

TEST(CliFlags, MalformedShardsAreRefused) {
  TempDir dir;
  const std::string generate =
      "generate --poses " + hs_test::dataFile("gestures.csv") + " --out " + dir / "g";
  for (const char* shard : {" 1/3", "1/ 3", "1/3 ", "+1/3", "1/+3", "-0/3", "1/3/5", "0x1/3"})
    expectRefused(dir, generate + " --shard '" + shard + "'",
                  {"--shard: '", "is not a non-negative integer"});
  expectRefused(dir, generate + " --shard ''", {"--shard: '': expected I/N"});
  expectRefused(dir, generate + " --shard 3/3", {"--shard: shard 3 of 3"});
}

// Every flag that takes one of a fixed list of names: an unknown value is refused with a
// message listing the library's names (in its order), and the help of the flag lists each.
TEST(CliFlags, UnknownNamesAreRefusedListingTheLibrarysNames) {
  TempDir dir;
  const std::string generate =
      "generate --poses " + hs_test::dataFile("gestures.csv") + " --out " + dir / "g";
  const std::string sample = "sample --out " + dir / "s.csv";
  const struct {
    std::string command, flag;
    const std::vector<std::string>& names;
  } lists[] = {
      {sample, "--mode", hs::sampleModeNames()},
      {sample, "--shapes", hs::shapeModeNames()},
      {"generate --out " + dir / "g", "--sample", hs::sampleModeNames()},
      {generate, "--mesh", hs::meshFormatNames()},
      {generate, "--exr-compression", hs::exrCodecNames()},
      {generate, "--backend", hs::backendNames()},
      {generate, "--format", hs::poseFormatNames()},
      {generate, "--joint-order", hs::jointOrderNames()},
      {generate, "--hand", hs::handSideNames()},
      {generate + " --views 2", "--camera-setup", hs::SampledCameras::setupNames()},
  };
  for (const auto& l : lists) {
    SCOPED_TRACE(l.flag);
    ASSERT_FALSE(l.names.empty());
    // CLI11's IsMember: "--flag: bogus not in {a,b,c}".
    expectRefused(dir, l.command + " " + l.flag + " bogus",
                  {l.flag + ": bogus not in {" + hs::joinNames(l.names, ",") + "}"});
    const std::string help = hs_test::runCli(l.command + " --help").output;
    const size_t at = help.find("  " + l.flag + " ");
    ASSERT_NE(at, std::string::npos) << help;
    std::string entry = help.substr(at, help.find("\n  -", at + 1) - at);
    entry = entry.substr(entry.find('}') + 1); // the description, after CLI11's {a,b,c}
    for (const std::string& name : l.names)
      EXPECT_NE(entry.find(name), std::string::npos) << name << " not in: " << entry;
  }
  // --maps is a comma list, checked by the library's parser; its message lists its names.
  expectRefused(dir, generate + " --maps exr,bogus",
                {"--maps: unknown map format 'bogus' in 'exr,bogus' (a comma list of " +
                 hs::joinNames(hs::mapFormatNames()) + "; or none)"});
  // --camera takes presets, 'all', a list or a file: an unknown preset lists the presets.
  expectRefused(dir, generate + " --camera bogus",
                {"unknown camera preset \"bogus\" (presets: " +
                 hs::joinNames(hs::cameraPresetNames()) + ", or"});
  const std::string help = hs_test::runCli("generate --help").output;
  for (const char* flag : {"--maps", "--camera"}) {
    const size_t at = help.find(std::string("  ") + flag + " ");
    ASSERT_NE(at, std::string::npos) << help;
    const std::string entry = help.substr(at, help.find("\n  -", at + 1) - at);
    const std::vector<std::string>& names =
        flag == std::string("--maps") ? hs::mapFormatNames() : hs::cameraPresetNames();
    for (const std::string& name : names)
      EXPECT_NE(entry.find(name), std::string::npos) << name << " not in: " << entry;
  }
}

// The library's parsers refuse an unknown name listing the same names.
TEST(CliFlags, ParsersListTheirNamesForAnUnknownValue) {
  auto message = [](auto parse) {
    try {
      parse();
    } catch (const hs::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string bogus = "bogus";
  const struct {
    std::string message;
    const std::vector<std::string>& names;
  } cases[] = {
      {message([&] { hs::parseSampleMode(bogus); }), hs::sampleModeNames()},
      {message([&] { hs::parseShapeMode(bogus); }), hs::shapeModeNames()},
      {message([&] { hs::parseMeshFormat(bogus); }), hs::meshFormatNames()},
      {message([&] { hs::parseExrCodec(bogus); }), hs::exrCodecNames()},
      {message([&] { hs::parseBackend(bogus); }), hs::backendNames()},
      {message([&] { hs::parseHandSide(bogus); }), hs::handSideNames()},
      {message([&] { hs::jointOrder(bogus); }), hs::jointOrderNames()},
  };
  for (const auto& c : cases) {
    EXPECT_NE(c.message.find("'bogus'"), std::string::npos) << c.message;
    EXPECT_NE(c.message.find(hs::joinNames(c.names)), std::string::npos) << c.message;
  }
  // Each name parses, to the enum value of its position.
  for (size_t i = 0; i < hs::sampleModeNames().size(); ++i)
    EXPECT_EQ(size_t(hs::parseSampleMode(hs::sampleModeNames()[i])), i);
  for (size_t i = 0; i < hs::shapeModeNames().size(); ++i)
    EXPECT_EQ(size_t(hs::parseShapeMode(hs::shapeModeNames()[i])), i);
  for (size_t i = 0; i < hs::meshFormatNames().size(); ++i)
    EXPECT_EQ(size_t(hs::parseMeshFormat(hs::meshFormatNames()[i])), i);
  for (size_t i = 0; i < hs::exrCodecNames().size(); ++i)
    EXPECT_EQ(size_t(hs::parseExrCodec(hs::exrCodecNames()[i])), i);
  for (size_t i = 0; i < hs::backendNames().size(); ++i)
    EXPECT_EQ(size_t(hs::parseBackend(hs::backendNames()[i])), i);
}

} // namespace
