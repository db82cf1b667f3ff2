// Row ranges of pose files (PoseFileOptions::first / count): a range reads exactly rows
// [first, first + count) of the file, global indices and row numbers in messages count from
// the start of the file, rows before the range are skipped without parsing.
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/poses/pose_io.h"
#include "host/poses/pose_source.h"
#include "host/util/error.h"
#include "host/util/npy.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace {

using hs_test::defaultProfile;
using hs_test::errorOf;
using hs_test::TempDir;
using hs_test::writeBytes;

constexpr size_t kRows = 200;

// Values inside the default profile's limits (coupled ones too), different in every row.
std::vector<float> sampleValues(size_t rows) {
  const hs::HandProfile& p = defaultProfile();
  std::vector<float> v(rows * hs::kNumDofs);
  for (size_t r = 0; r < rows; ++r)
    for (int i = 0; i < hs::kNumDofs; ++i) {
      const float t = float((r * 37 + size_t(i) * 11) % 97) / 96.0f;
      v[r * hs::kNumDofs + size_t(i)] = p.limits[i].lo + t * (p.limits[i].hi - p.limits[i].lo);
    }
  // A coupled DOF (the DIPs) scaled into its coupled range at the row's other value instead.
  for (size_t r = 0; r < rows; ++r)
    for (const hs::CoupledLimit& c : p.coupled) {
      float* pose = &v[r * hs::kNumDofs];
      const hs::DofLimit lim = hs::limitInPose(p, c.dof, pose);
      pose[c.dof] = std::min(lim.hi, lim.lo + (pose[c.dof] - p.limits[c.dof].lo) /
                                                  (p.limits[c.dof].hi - p.limits[c.dof].lo) *
                                                  (lim.hi - lim.lo));
    }
  return v;
}

// CSV: an id column ("r<row>", 0-based), then every DOF in canonical order. `edit(row, fields)`
// may change a row's fields (row 0-based; fields[0] is the id, fields[1 + dof] a DOF).
std::string csvText(const std::vector<float>& values, size_t rows,
                    const std::function<void(size_t, std::vector<std::string>&)>& edit = {}) {
  std::string text = "id";
  for (const hs::DofInfo& d : hs::dofTable()) text += std::string(",") + d.name;
  text += "\n";
  char buf[40];
  for (size_t r = 0; r < rows; ++r) {
    std::vector<std::string> fields = {"r" + std::to_string(r)};
    for (int c = 0; c < hs::kNumDofs; ++c) {
      std::snprintf(buf, sizeof buf, "%.9g", double(values[r * hs::kNumDofs + size_t(c)]));
      fields.push_back(buf);
    }
    if (edit) edit(r, fields);
    std::string line;
    for (size_t k = 0; k < fields.size(); ++k) line += (k ? "," : "") + fields[k];
    text += line + "\n";
  }
  return text;
}

void writeNpyPoses(const std::string& path, const std::vector<float>& values, size_t rows) {
  hs::writeNpy(path, hs::NpyType::kFloat32, {rows, size_t(hs::kNumDofs)}, values.data());
}

hs::PoseFileOptions range(size_t first, size_t count, bool clamp = false) {
  hs::PoseFileOptions o;
  o.clamp = clamp;
  o.first = first;
  o.count = count;
  return o;
}

// Rows [first, first + n) of `whole`.
hs::PoseBatch rowsOf(const hs::PoseBatch& whole, size_t first, size_t n) {
  hs::PoseBatch out;
  out.count = n;
  out.values.assign(whole.values.begin() + long(first * hs::kNumDofs),
                    whole.values.begin() + long((first + n) * hs::kNumDofs));
  out.ids.assign(whole.ids.begin() + long(first), whole.ids.begin() + long(first + n));
  return out;
}

struct Case {
  size_t first, count, chunk;
};

const Case kCases[] = {
    {0, SIZE_MAX, 7},   {0, 50, 64},        {13, 40, 7},  {13, 40, 1}, {1, SIZE_MAX, 1000},
    {150, 100, 16},     {150, 50, 50},      {199, 5, 3},  {57, 0, 8},  {64, 64, 64},
    {199, SIZE_MAX, 1}, {200, SIZE_MAX, 4}, {200, 10, 4}, {500, 3, 2}, {SIZE_MAX - 1, 5, 2},
};

void checkRanges(const std::string& path, bool csv) {
  const hs::PoseBatch whole = hs::readPoses(path, defaultProfile());
  ASSERT_EQ(whole.count, kRows);
  EXPECT_EQ(whole.values, sampleValues(kRows));
  if (csv) {
    ASSERT_EQ(whole.ids.size(), kRows);
    EXPECT_EQ(whole.ids[17], "r17");
  }
  for (const Case& c : kCases) {
    SCOPED_TRACE(path + " first " + std::to_string(c.first) + " count " + std::to_string(c.count) +
                 " chunk " + std::to_string(c.chunk));
    const size_t want = c.first >= kRows ? 0 : std::min(c.count, kRows - c.first);
    auto source = hs::openPoseFile(path, defaultProfile(), range(c.first, c.count));
    EXPECT_EQ(source->totalHint(), want);
    EXPECT_EQ(source->nextIndex(), c.first);
    EXPECT_EQ(source->name(), path);
    const hs::PoseBatch got = hs_test::readAllChunks(*source, c.chunk, c.first, want);
    ASSERT_EQ(got.count, want);
    const hs::PoseBatch expect = rowsOf(whole, std::min(c.first, kRows), want);
    EXPECT_EQ(got.values, expect.values);
    EXPECT_EQ(got.ids, expect.ids);
    if (csv && want > 0) {
      EXPECT_EQ(got.ids.front(), "r" + std::to_string(c.first));
    }
    EXPECT_EQ(source->clampedCount(), 0u);
  }
}

TEST(PoseSourceRange, CsvRangesMatchRowsOfReadPoses) {
  TempDir dir;
  const std::string path = dir.file("poses.csv");
  writeBytes(path, csvText(sampleValues(kRows), kRows));
  checkRanges(path, true);
}

TEST(PoseSourceRange, NpyRangesMatchRowsOfReadPoses) {
  TempDir dir;
  const std::string path = dir.file("poses.npy");
  writeNpyPoses(path, sampleValues(kRows), kRows);
  checkRanges(path, false);
}

// Reads [first, first + count) in chunks of `chunk` until it throws; returns the message. The
// chunks wholly before absolute 0-based row `bad` come out with the right values first.
std::string errorInRange(const std::string& path, size_t first, size_t count, size_t chunk,
                         size_t bad, const hs::PoseBatch& good) {
  auto source = hs::openPoseFile(path, defaultProfile(), range(first, count));
  const size_t before = (bad - first) / chunk * chunk; // rows in whole chunks before it
  hs::PoseBatch part;
  size_t got = 0;
  const std::string msg = errorOf([&] {
    for (;;) {
      source->next(part, chunk);
      if (part.count == 0) return; // errorOf reports the missing error
      for (size_t r = 0; r < part.count; ++r)
        EXPECT_TRUE(
            std::equal(part.pose(r), part.pose(r) + hs::kNumDofs, good.pose(first + got + r)))
            << "row " << first + got + r + 1;
      got += part.count;
    }
  });
  EXPECT_EQ(got, before) << path;
  EXPECT_EQ(source->nextIndex(), first + before) << path;
  EXPECT_EQ(errorOf([&] { source->next(part, chunk); }), msg); // sticky
  return msg;
}

// Reads the range to the end; it must not throw, and must equal those rows of `good`.
void noErrorInRange(const std::string& path, size_t first, size_t count, size_t chunk,
                    const hs::PoseBatch& good) {
  SCOPED_TRACE(path + " first " + std::to_string(first) + " count " + std::to_string(count));
  const size_t want = std::min(count, kRows - first);
  try {
    auto source = hs::openPoseFile(path, defaultProfile(), range(first, count));
    const hs::PoseBatch got = hs_test::readAllChunks(*source, chunk, first, want);
    EXPECT_EQ(got.values, rowsOf(good, first, want).values);
  } catch (const hs::Error& e) {
    ADD_FAILURE() << "unexpected error: " << e.what();
  }
}

TEST(PoseSourceRange, CsvErrorsOutsideTheRangeAreSkippedInsideNamedByAbsoluteRow) {
  TempDir dir;
  const std::vector<float> values = sampleValues(kRows);
  const std::string good_path = dir.file("good.csv"), bad_path = dir.file("bad.csv");
  writeBytes(good_path, csvText(values, kRows));
  const hs::PoseBatch good = hs::readPoses(good_path, defaultProfile());
  const int rot_y = hs::findDof("rot_y"), pip = hs::findDof("index_pip_flex");
  ASSERT_GE(rot_y, 0);
  ASSERT_GE(pip, 0);
  // Row index 9 (row 10): not a number; row index 29 (row 30): outside the limits; row index
  // 40 (row 41): wrong field count.
  writeBytes(bad_path, csvText(values, kRows, [&](size_t r, std::vector<std::string>& f) {
               if (r == 9) f[size_t(1 + rot_y)] = "abc";
               if (r == 29) f[size_t(1 + pip)] = "1000";
               if (r == 40) f.pop_back();
             }));
  // The file as a whole fails at row 10 (readPoses does not check limits).
  const std::string parse_msg =
      bad_path + ": row 10 (line 11), column 'rot_y': not a number ('abc')";
  EXPECT_EQ(errorOf([&] { hs::readPoses(bad_path, defaultProfile()); }), parse_msg);

  // Bad rows before the range (skipped, not parsed) or after it (never read): no error.
  noErrorInRange(bad_path, 0, 9, 4, good);
  noErrorInRange(bad_path, 41, 100, 7, good);
  noErrorInRange(bad_path, 41, SIZE_MAX, 1000, good);
  noErrorInRange(bad_path, 10, 19, 5, good); // rows 11..29: between the bad ones

  // A bad row inside the range: the message names row first + offset + 1, i.e. the row of
  // the file, whatever the range and chunk.
  for (size_t chunk : {1, 2, 3, 64}) {
    for (size_t first : {0, 5, 9}) {
      SCOPED_TRACE("first " + std::to_string(first) + " chunk " + std::to_string(chunk));
      const size_t offset = 9 - first;
      const std::string row = std::to_string(first + offset + 1);
      EXPECT_EQ(errorInRange(bad_path, first, 30, chunk, 9, good),
                bad_path + ": row " + row + " (line " + std::to_string(first + offset + 2) +
                    "), column 'rot_y': not a number ('abc')");
    }
    for (size_t first : {10, 20, 29}) {
      SCOPED_TRACE("first " + std::to_string(first) + " chunk " + std::to_string(chunk));
      const std::string msg = errorInRange(bad_path, first, 5 + 29 - first, chunk, 29, good);
      EXPECT_EQ(msg.find(bad_path + ": row 30, column 'index_pip_flex': value 1000 outside"), 0u)
          << msg;
    }
    {
      SCOPED_TRACE("field count, chunk " + std::to_string(chunk));
      EXPECT_EQ(errorInRange(bad_path, 35, 10, chunk, 40, good),
                bad_path + ": row 41 (line 42): expected 27 fields, found 26");
    }
  }

  // Clamping inside a range: only the range's value is counted.
  auto clamped = hs::openPoseFile(bad_path, defaultProfile(), range(25, 10, true));
  const hs::PoseBatch got = hs_test::readAllChunks(*clamped, 4, 25, 10);
  EXPECT_EQ(clamped->clampedCount(), 1u);
  EXPECT_EQ(got.pose(4)[pip], defaultProfile().limits[size_t(pip)].hi);
}

TEST(PoseSourceRange, NpyErrorsOutsideTheRangeAreSkippedInsideNamedByAbsoluteRow) {
  TempDir dir;
  std::vector<float> values = sampleValues(kRows);
  hs::PoseBatch good;
  good.count = kRows;
  good.values = values;
  good.ids.assign(kRows, "");
  const int rot_x = hs::findDof("rot_x"), pip = hs::findDof("index_pip_flex");
  values[9 * hs::kNumDofs + size_t(rot_x)] = std::numeric_limits<float>::quiet_NaN();
  values[29 * hs::kNumDofs + size_t(pip)] = 1000.0f;
  const std::string bad_path = dir.file("bad.npy");
  writeNpyPoses(bad_path, values, kRows);

  noErrorInRange(bad_path, 0, 9, 4, good);
  noErrorInRange(bad_path, 10, 19, 5, good);
  noErrorInRange(bad_path, 30, SIZE_MAX, 64, good);
  noErrorInRange(bad_path, 30, SIZE_MAX, 1, good);

  for (size_t chunk : {1, 2, 3, 64}) {
    for (size_t first : {0, 5, 9}) {
      SCOPED_TRACE("first " + std::to_string(first) + " chunk " + std::to_string(chunk));
      const size_t offset = 9 - first;
      EXPECT_EQ(errorInRange(bad_path, first, 30, chunk, 9, good),
                bad_path + ": row " + std::to_string(first + offset + 1) + ", column " +
                    std::to_string(rot_x + 1) + " 'rot_x': not finite");
    }
    for (size_t first : {10, 20, 29}) {
      SCOPED_TRACE("first " + std::to_string(first) + " chunk " + std::to_string(chunk));
      const std::string msg = errorInRange(bad_path, first, 5 + 29 - first, chunk, 29, good);
      EXPECT_EQ(msg.find(bad_path + ": row 30, column 'index_pip_flex': value 1000 outside"), 0u)
          << msg;
    }
  }
}

} // namespace
