#include "host/model/profile.h"
#include "host/poses/pose_io.h"
#include "host/poses/pose_source.h"
#include "host/util/error.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <unistd.h>
#include <vector>

namespace {

using hs_test::readBytes;
using hs_test::TempDir;
using hs_test::writeBytes;

namespace fs = std::filesystem;

using hs_test::defaultProfile;

using hs_test::errorOf;

std::string csvError(const TempDir& dir, const std::string& contents) {
  std::string path = dir.file("poses.csv");
  writeBytes(path, contents);
  return errorOf([&] { hs::readPoses(path, defaultProfile()); });
}

// Independent of any production writer: header by hand, version 1.0.
std::string npyFile(const std::string& descr, const std::string& shape, bool fortran,
                    const std::string& payload, const char* magic = "\x93NUMPY") {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") +
                     ", 'shape': " + shape + ", }";
  size_t total = 6 + 2 + 2 + dict.size() + 1;
  dict.append((64 - total % 64) % 64, ' ');
  dict += '\n';
  std::string out(magic, 6);
  out += '\x01';
  out += '\x00';
  out += char(dict.size() & 0xff);
  out += char(dict.size() >> 8);
  return out + dict + payload;
}

template <class T> std::string rawBytes(const std::vector<T>& values) {
  return std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

std::vector<float> samplePoses(size_t rows) {
  std::vector<float> v(rows * hs::kNumDofs);
  for (size_t i = 0; i < v.size(); ++i) v[i] = float(i % 97) * 0.37f - 11.125f + 1e-3f * i;
  return v;
}

TEST(PoseIo, CsvRoundTripSubsetShuffled) {
  TempDir dir;
  hs::HandProfile profile = defaultProfile();
  for (int i = 0; i < hs::kNumDofs; ++i) profile.rest[i] = 0.5f * float(i + 1);
  std::string path = dir.file("subset.csv");
  writeBytes(path, "tz, id ,index_pip_flex,rot_y\n"
                   "12.5,first,30,-45.25\n"
                   "  -7 ,second, 0.125 ,1e2\n");
  hs::PoseBatch batch = hs::readPoses(path, profile);
  ASSERT_EQ(batch.count, 2u);
  ASSERT_EQ(batch.values.size(), 2u * hs::kNumDofs);
  ASSERT_EQ(batch.ids.size(), 2u);
  EXPECT_EQ(batch.ids[0], "first");
  EXPECT_EQ(batch.ids[1], "second");
  const int tz = hs::findDof("tz"), pip = hs::findDof("index_pip_flex"),
            rot_y = hs::findDof("rot_y");
  EXPECT_EQ(batch.pose(0)[tz], 12.5f);
  EXPECT_EQ(batch.pose(0)[pip], 30.0f);
  EXPECT_EQ(batch.pose(0)[rot_y], -45.25f);
  EXPECT_EQ(batch.pose(1)[tz], -7.0f);
  EXPECT_EQ(batch.pose(1)[pip], 0.125f);
  EXPECT_EQ(batch.pose(1)[rot_y], 100.0f);
  for (size_t r = 0; r < 2; ++r)
    for (int i = 0; i < hs::kNumDofs; ++i)
      if (i != tz && i != pip && i != rot_y) {
        EXPECT_EQ(batch.pose(r)[i], profile.rest[i]) << i;
      }
}

TEST(PoseIo, CsvAllColumnsExactFloatsCrLfAndTrailingBlankLines) {
  TempDir dir;
  std::vector<float> values = samplePoses(3);
  std::string text;
  for (int i = 0; i < hs::kNumDofs; ++i) text += std::string(i ? "," : "") + hs::dofTable()[i].name;
  text += "\r\n";
  char buf[32];
  for (size_t r = 0; r < 3; ++r) {
    for (int i = 0; i < hs::kNumDofs; ++i) {
      std::snprintf(buf, sizeof buf, "%.9g", double(values[r * hs::kNumDofs + i]));
      text += std::string(i ? "," : "") + buf;
    }
    text += "\r\n";
  }
  text += "\r\n  \n\n";
  std::string path = dir.file("all.csv");
  writeBytes(path, text);
  hs::PoseBatch batch = hs::readPoses(path, defaultProfile());
  ASSERT_EQ(batch.count, 3u);
  EXPECT_EQ(batch.values, values);
  EXPECT_EQ(batch.ids, std::vector<std::string>(3, ""));
}

TEST(PoseIo, CsvUnknownColumn) {
  TempDir dir;
  std::string msg = csvError(dir, "tz,index_mcp_flx\n1,2\n");
  EXPECT_NE(msg.find("poses.csv"), std::string::npos) << msg;
  EXPECT_NE(msg.find("header, column 2 'index_mcp_flx': unknown DOF"), std::string::npos) << msg;
}

TEST(PoseIo, CsvDuplicateColumn) {
  TempDir dir;
  std::string msg = csvError(dir, "tz,rot_x,tz\n1,2,3\n");
  EXPECT_NE(msg.find("poses.csv: header, column 3 'tz': duplicate column"), std::string::npos)
      << msg;
  msg = csvError(dir, "id,tz,id\na,1,b\n");
  EXPECT_NE(msg.find("poses.csv: header, column 3 'id': duplicate column"), std::string::npos)
      << msg;
}

TEST(PoseIo, CsvNonNumeric) {
  TempDir dir;
  std::string msg = csvError(dir, "tz,rot_x\n1,2\n3,abc\n");
  EXPECT_NE(msg.find("poses.csv: row 2 (line 3), column 'rot_x': not a number"), std::string::npos)
      << msg;
  msg = csvError(dir, "tz,rot_x\n1,2x\n");
  EXPECT_NE(msg.find("poses.csv: row 1 (line 2), column 'rot_x': not a number"), std::string::npos)
      << msg;
}

TEST(PoseIo, CsvEmptyField) {
  TempDir dir;
  std::string msg = csvError(dir, "tz,rot_x\n1,2\n4,5\n , 6\n");
  EXPECT_NE(msg.find("poses.csv: row 3 (line 4), column 'tz': empty field"), std::string::npos)
      << msg;
}

TEST(PoseIo, CsvNaN) {
  TempDir dir;
  std::string msg = csvError(dir, "tz,rot_x\n1,nan\n");
  EXPECT_NE(msg.find("poses.csv: row 1 (line 2), column 'rot_x': not finite"), std::string::npos)
      << msg;
}

TEST(PoseIo, CsvInf) {
  TempDir dir;
  std::string msg = csvError(dir, "tz,rot_x\n1,2\n-inf,3\n");
  EXPECT_NE(msg.find("poses.csv: row 2 (line 3), column 'tz': not finite"), std::string::npos)
      << msg;
  // Finite as text but not as a float.
  msg = csvError(dir, "tz,rot_x\n1e39,3\n");
  EXPECT_NE(msg.find("poses.csv: row 1 (line 2), column 'tz': number out of range"),
            std::string::npos)
      << msg;
}

TEST(PoseIo, CsvWrongFieldCount) {
  TempDir dir;
  std::string msg = csvError(dir, "tz,rot_x\n1,2\n3,4,5\n");
  EXPECT_NE(msg.find("poses.csv: row 2 (line 3): expected 2 fields, found 3"), std::string::npos)
      << msg;
  msg = csvError(dir, "tz,rot_x\n1\n");
  EXPECT_NE(msg.find("poses.csv: row 1 (line 2): expected 2 fields, found 1"), std::string::npos)
      << msg;
}

TEST(PoseIo, CsvBlankLineInMiddle) {
  TempDir dir;
  std::string msg = csvError(dir, "tz,rot_x\r\n1,2\r\n\r\n3,4\r\n");
  EXPECT_NE(msg.find("poses.csv: row 2 (line 3): expected 2 fields, found 0"), std::string::npos)
      << msg;
}

TEST(PoseIo, CsvHeaderOnlyAndEmptyFile) {
  TempDir dir;
  std::string msg = csvError(dir, "tz,rot_x\n\n");
  EXPECT_NE(msg.find("poses.csv"), std::string::npos) << msg;
  EXPECT_NE(msg.find("header only"), std::string::npos) << msg;
  msg = csvError(dir, "");
  EXPECT_NE(msg.find("poses.csv: empty file"), std::string::npos) << msg;
  msg = csvError(dir, " \n\r\n");
  EXPECT_NE(msg.find("poses.csv: empty file"), std::string::npos) << msg;
}

TEST(PoseIo, CsvQuotedFieldsRejected) {
  TempDir dir;
  std::string msg = csvError(dir, "id,tz\n\"a\",1\n");
  EXPECT_NE(msg.find("poses.csv: row 1 (line 2), column 'id': quoted fields are not supported"),
            std::string::npos)
      << msg;
}

TEST(PoseIo, CsvLargeFileParsesEveryRow) {
  TempDir dir;
  const size_t rows = 100000;
  std::string text = "id";
  for (int i = 0; i < hs::kNumDofs; ++i) text += std::string(",") + hs::dofTable()[i].name;
  text += '\n';
  char buf[32];
  for (size_t r = 0; r < rows; ++r) {
    text += "pose_" + std::to_string(r);
    for (int i = 0; i < hs::kNumDofs; ++i) {
      std::snprintf(buf, sizeof buf, ",%.6g", double(r % 50) * 0.731 - 3.0 + i);
      text += buf;
    }
    text += '\n';
  }
  std::string path = dir.file("large.csv");
  writeBytes(path, text);
  hs::PoseBatch batch = hs::readPoses(path, defaultProfile());
  ASSERT_EQ(batch.count, rows);
  EXPECT_EQ(batch.ids[rows - 1], "pose_99999");
  // Speed is measured in bench/ (BM_ReadPosesCsv), not here.
  EXPECT_FLOAT_EQ(batch.pose(rows - 1)[3], float(double(99999 % 50) * 0.731 - 3.0 + 3));
}

TEST(PoseIo, NpyFloat32) {
  TempDir dir;
  std::vector<float> values = samplePoses(4);
  values[5] = std::numeric_limits<float>::denorm_min();
  values[6] = -0.0f;
  std::string path = dir.file("poses.npy");
  writeBytes(path, npyFile("<f4", "(4, 26)", false, rawBytes(values)));
  hs::PoseBatch batch = hs::readPoses(path, defaultProfile());
  ASSERT_EQ(batch.count, 4u);
  EXPECT_EQ(0, std::memcmp(batch.values.data(), values.data(), values.size() * sizeof(float)));
  EXPECT_EQ(batch.ids, std::vector<std::string>(4, ""));
}

TEST(PoseIo, NpyFloat64) {
  TempDir dir;
  std::vector<float> expected = samplePoses(3);
  std::vector<double> values(expected.begin(), expected.end());
  std::string path = dir.file("poses.npy");
  writeBytes(path, npyFile("<f8", "(3, 26)", false, rawBytes(values)));
  hs::PoseBatch batch = hs::readPoses(path, defaultProfile());
  ASSERT_EQ(batch.count, 3u);
  EXPECT_EQ(batch.values, expected);
  // 0.1 is not a float: converted to the nearest one.
  values.assign(26, 0.1);
  writeBytes(path, npyFile("<f8", "(1,26)", false, rawBytes(values)));
  batch = hs::readPoses(path, defaultProfile());
  EXPECT_EQ(batch.values, std::vector<float>(26, 0.1f));
}

TEST(PoseIo, NpyVersion2Header) {
  TempDir dir;
  std::vector<float> values = samplePoses(2);
  std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 26), }";
  dict.append((64 - (12 + dict.size() + 1) % 64) % 64, ' ');
  dict += '\n';
  std::string bytes("\x93NUMPY\x02\x00", 8);
  for (int i = 0; i < 4; ++i) bytes += char((dict.size() >> (8 * i)) & 0xff);
  std::string path = dir.file("v2.npy");
  writeBytes(path, bytes + dict + rawBytes(values));
  EXPECT_EQ(hs::readPoses(path, defaultProfile()).values, values);
}

std::string npyError(const TempDir& dir, const std::string& bytes) {
  std::string path = dir.file("bad.npy");
  writeBytes(path, bytes);
  return errorOf([&] { hs::readPoses(path, defaultProfile()); });
}

TEST(PoseIo, NpyErrors) {
  TempDir dir;
  std::string one_row = rawBytes(samplePoses(1));
  std::string msg = npyError(dir, npyFile("<f4", "(1, 26)", false, one_row, "\x93NUMPX"));
  EXPECT_NE(msg.find("bad.npy: not an .npy file (bad magic)"), std::string::npos) << msg;

  msg = npyError(dir, npyFile("<i4", "(1, 26)", false, one_row));
  EXPECT_NE(msg.find("bad.npy: dtype '<i4' not supported"), std::string::npos) << msg;
  msg = npyError(dir, npyFile(">f4", "(1, 26)", false, one_row));
  EXPECT_NE(msg.find("bad.npy: dtype '>f4' not supported"), std::string::npos) << msg;

  msg = npyError(dir, npyFile("<f4", "(1, 25)", false, one_row.substr(0, 25 * 4)));
  EXPECT_NE(msg.find("bad.npy: shape (1, 25) not supported"), std::string::npos) << msg;
  msg = npyError(dir, npyFile("<f4", "(26,)", false, one_row));
  EXPECT_NE(msg.find("bad.npy: shape (26,) not supported"), std::string::npos) << msg;
  msg = npyError(dir, npyFile("<f4", "(0, 26)", false, ""));
  EXPECT_NE(msg.find("bad.npy: shape (0, 26) not supported"), std::string::npos) << msg;

  msg = npyError(dir, npyFile("<f4", "(1, 26)", true, one_row));
  EXPECT_NE(msg.find("bad.npy: fortran_order True not supported"), std::string::npos) << msg;

  msg = npyError(dir, npyFile("<f4", "(1, 26)", false, one_row.substr(0, 103)));
  EXPECT_NE(msg.find("bad.npy: truncated data: expected 104 data bytes, found 103"),
            std::string::npos)
      << msg;
  msg = npyError(dir, npyFile("<f4", "(1, 26)", false, one_row + "x"));
  EXPECT_NE(msg.find("bad.npy: extra bytes after the data: expected 104 data bytes, found 105"),
            std::string::npos)
      << msg;

  msg = npyError(dir, std::string("\x93NUMPY\x01\x00\xff\x00{'descr'", 17));
  EXPECT_NE(msg.find("bad.npy: bad .npy header"), std::string::npos) << msg;
}

TEST(PoseIo, NpyNonFiniteNamesRowAndColumn) {
  TempDir dir;
  std::vector<float> values = samplePoses(3);
  values[2 * hs::kNumDofs + 20] = std::numeric_limits<float>::quiet_NaN();
  std::string msg = npyError(dir, npyFile("<f4", "(3, 26)", false, rawBytes(values)));
  EXPECT_NE(msg.find("bad.npy: row 3, column 21 'rot_x': not finite"), std::string::npos) << msg;

  std::vector<double> wide(26, 1.0);
  wide[25] = 1e300; // finite as float64, not as float32
  msg = npyError(dir, npyFile("<f8", "(1, 26)", false, rawBytes(wide)));
  EXPECT_NE(msg.find("bad.npy: row 1, column 26 'tz'"), std::string::npos) << msg;
}

TEST(PoseIo, UnknownExtensionAndMissingFile) {
  TempDir dir;
  std::string path = dir.file("poses.txt");
  writeBytes(path, "tz\n1\n");
  std::string msg = errorOf([&] { hs::readPoses(path, defaultProfile()); });
  EXPECT_NE(msg.find("poses.txt"), std::string::npos) << msg;
  EXPECT_NE(msg.find(".csv or .npy"), std::string::npos) << msg;
  msg = errorOf([&] { hs::readPoses(dir.file("missing.csv"), defaultProfile()); });
  EXPECT_NE(msg.find("missing.csv: cannot read: "), std::string::npos) << msg;
}

TEST(PoseIo, ApplyLimitsErrorNamesRowAndDof) {
  const hs::HandProfile& profile = defaultProfile();
  hs::PoseBatch batch;
  batch.count = 3;
  batch.values.assign(3 * hs::kNumDofs, 0.0f);
  batch.ids.assign(3, "");
  const int pip = hs::findDof("index_pip_flex");
  batch.pose(0)[pip] = profile.limits[pip].hi; // inclusive bounds
  batch.pose(1)[pip] = profile.limits[pip].lo;
  EXPECT_EQ(hs::applyLimits(batch, profile, false, "in.csv"), 0u);
  batch.pose(2)[pip] = profile.limits[pip].hi + 0.5f;
  std::string msg = errorOf([&] { hs::applyLimits(batch, profile, false, "in.csv"); });
  EXPECT_NE(msg.find("in.csv: row 3, column 'index_pip_flex': value 110.5 outside the joint "
                     "limits [-5, 110] (clamping is off)"),
            std::string::npos)
      << msg;
}

// An out-of-range value is told apart by its type (a front end adds how to clamp), a value
// that no clamp could fix (not finite) is not; both from a file and from applyLimits.
TEST(PoseIo, OutOfRangeValuesRaiseOutOfRangeErrorOthersDoNot) {
  TempDir dir;
  auto kind = [&](const std::string& csv) {
    const std::string path = dir.file("in.csv");
    writeBytes(path, csv);
    try {
      hs::HandProfile profile = defaultProfile();
      std::unique_ptr<hs::PoseSource> source = hs::openPoseFile(path, profile);
      hs::PoseBatch batch;
      source->next(batch, 64);
    } catch (const hs::OutOfRangeError&) {
      return std::string("out of range");
    } catch (const hs::Error&) {
      return std::string("other");
    }
    return std::string("none");
  };
  EXPECT_EQ(kind("index_pip_flex\n10\n500\n"), "out of range");
  EXPECT_EQ(kind("index_pip_flex,shape_scale\n10,1\n10,1.5\n"), "out of range");
  EXPECT_EQ(kind("index_pip_flex\n10\ninf\n"), "other");
  EXPECT_EQ(kind("index_pip_flex\n10\nabc\n"), "other");
  EXPECT_EQ(kind("index_pip_flex\n10\n"), "none");

  const hs::HandProfile& profile = defaultProfile();
  hs::PoseBatch batch;
  batch.count = 1;
  batch.values.assign(hs::kNumDofs, 0.0f);
  batch.ids.assign(1, "");
  batch.pose(0)[hs::findDof("index_pip_flex")] = 500.0f;
  EXPECT_THROW(hs::applyLimits(batch, profile, false, "in.csv"), hs::OutOfRangeError);
}

TEST(PoseIo, ApplyLimitsClamp) {
  const hs::HandProfile& profile = defaultProfile();
  hs::PoseBatch batch;
  batch.count = 2;
  batch.values.assign(2 * hs::kNumDofs, 0.0f);
  batch.ids.assign(2, "");
  const int pip = hs::findDof("index_pip_flex"), tx = hs::findDof("tx");
  batch.pose(0)[pip] = 1000.0f;
  batch.pose(1)[pip] = -1000.0f;
  batch.pose(1)[tx] = -1e6f;
  std::vector<float> before = batch.values;
  EXPECT_EQ(hs::applyLimits(batch, profile, true, "in.csv"), 3u);
  EXPECT_EQ(batch.pose(0)[pip], profile.limits[pip].hi);
  EXPECT_EQ(batch.pose(1)[pip], profile.limits[pip].lo);
  EXPECT_EQ(batch.pose(1)[tx], profile.limits[tx].lo);
  for (size_t i = 0; i < before.size(); ++i)
    if (i != size_t(pip) && i != hs::kNumDofs + size_t(pip) && i != hs::kNumDofs + size_t(tx)) {
      EXPECT_EQ(batch.values[i], before[i]) << i;
    }
  EXPECT_EQ(hs::applyLimits(batch, profile, true, "in.csv"), 0u);
}

// The default profile's coupled limit (little_dip_flex's max by little_pip_flex): beyond it a
// row is an error naming the file, the row and both DOFs, from a file and from applyLimits;
// clamping lowers the DIP to its limit at that PIP and leaves the PIP.
TEST(PoseIo, CoupledLimitErrorNamesRowAndBothDofs) {
  const hs::HandProfile& profile = defaultProfile();
  const int pip = hs::findDof("little_pip_flex"), dip = hs::findDof("little_dip_flex");
  const hs::CoupledLimit* c = hs::coupledLimitOf(profile, dip);
  ASSERT_NE(c, nullptr);
  ASSERT_EQ(c->by, pip);
  const float max_at_110 = c->upperAt(110.0f);
  ASSERT_LT(max_at_110, profile.limits[dip].hi); // the coupling bites at PIP 110
  TempDir dir;
  const std::string path = dir.file("in.csv");
  // Row 1 at the coupled boundary (inclusive), row 2 one degree beyond it; both inside the
  // single limits.
  writeBytes(path, "little_pip_flex,little_dip_flex\n110," + std::to_string(max_at_110) + "\n110," +
                       std::to_string(max_at_110 + 1) + "\n");
  const hs::PoseBatch whole = hs::readPoses(path, profile);
  ASSERT_EQ(whole.count, 2u);
  const std::string want = "row 2, columns 'little_dip_flex' and 'little_pip_flex': "
                           "little_dip_flex ";
  std::string msg = errorOf([&] {
    std::unique_ptr<hs::PoseSource> source = hs::openPoseFile(path, profile);
    hs::PoseBatch batch;
    source->next(batch, 64);
  });
  EXPECT_NE(msg.find(path + ": " + want), std::string::npos) << msg;
  EXPECT_NE(msg.find("above its coupled limit"), std::string::npos) << msg;
  EXPECT_NE(msg.find("at little_pip_flex 110 (clamping is off)"), std::string::npos) << msg;
  hs::PoseBatch batch = whole;
  EXPECT_THROW(hs::applyLimits(batch, profile, false, "in.csv"), hs::OutOfRangeError);
  msg = errorOf([&] { hs::applyLimits(batch, profile, false, "in.csv"); });
  EXPECT_NE(msg.find("in.csv: " + want), std::string::npos) << msg;

  // Clamped: to the boundary (the DIP only), counted once; again: nothing to clamp.
  EXPECT_EQ(hs::applyLimits(batch, profile, true, "in.csv"), 1u);
  EXPECT_EQ(batch.pose(1)[dip], max_at_110);
  EXPECT_EQ(batch.pose(1)[pip], 110.0f);
  EXPECT_EQ(batch.pose(0)[dip], whole.pose(0)[dip]);
  EXPECT_EQ(hs::applyLimits(batch, profile, true, "in.csv"), 0u);
  // Through the reader with clamping on: the same values.
  hs::PoseFileOptions clamp;
  clamp.clamp = true;
  std::unique_ptr<hs::PoseSource> source = hs::openPoseFile(path, profile, clamp);
  hs::PoseBatch read;
  source->next(read, 64);
  ASSERT_EQ(read.count, 2u);
  EXPECT_EQ(read.pose(1)[dip], max_at_110);
  EXPECT_EQ(source->clampedCount(), 1u);
  // A PIP beyond its own limit is clamped first, then the DIP to the coupled limit there.
  batch = whole;
  batch.pose(1)[pip] = 130.0f;
  batch.pose(1)[dip] = 90.0f;
  EXPECT_EQ(hs::applyLimits(batch, profile, true, "in.csv"), 2u);
  EXPECT_EQ(batch.pose(1)[pip], profile.limits[pip].hi);
  EXPECT_EQ(batch.pose(1)[dip], c->upperAt(profile.limits[pip].hi));
}

} // namespace
