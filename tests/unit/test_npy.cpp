// The .npy codec (host/util/npy.h): round trips, header text as numpy writes it, other
// writers' layouts, corrupt files.
#include "host/util/error.h"
#include "host/util/npy.h"
#include "tests/test_support.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace {

class Npy : public hs_test::FileTest {};

TEST_F(Npy, ReaderNamesMissingFiles) {
  std::string missing = path("missing.file");
  expectError([&] { hs::readNpy(missing); }, missing);
}

template <class T> std::vector<unsigned char> npyBytes(size_t count) {
  std::vector<T> values(count);
  for (size_t i = 0; i < count; ++i)
    values[i] = static_cast<T>((static_cast<double>(i) - 7.25) * 1.0625);
  std::vector<unsigned char> bytes(count * sizeof(T));
  if (count > 0) std::memcpy(bytes.data(), values.data(), bytes.size());
  return bytes;
}

TEST_F(Npy, RoundTripAllTypesAndShapes) {
  const std::vector<std::vector<size_t>> kShapes = {{5},       {0},       {2, 3}, {3, 0},
                                                    {2, 3, 3}, {4, 0, 2}, {}};
  for (hs::NpyType type : {hs::NpyType::kFloat32, hs::NpyType::kFloat64, hs::NpyType::kInt32}) {
    for (const std::vector<size_t>& shape : kShapes) {
      size_t count = 1;
      for (size_t extent : shape) count *= extent;
      std::vector<unsigned char> data = type == hs::NpyType::kFloat32   ? npyBytes<float>(count)
                                        : type == hs::NpyType::kFloat64 ? npyBytes<double>(count)
                                                                        : npyBytes<int32_t>(count);
      ASSERT_EQ(data.size(), count * hs::npyItemSize(type));
      std::string file = path("a.npy");
      hs::writeNpy(file, type, shape, data.data());

      std::string bytes = slurp(file);
      ASSERT_GE(bytes.size(), 10u);
      size_t header_length = static_cast<unsigned char>(bytes[8]) |
                             (static_cast<size_t>(static_cast<unsigned char>(bytes[9])) << 8);
      EXPECT_EQ((10 + header_length) % 64, 0u);
      EXPECT_EQ(bytes.size(), 10 + header_length + data.size());
      EXPECT_EQ(bytes[10 + header_length - 1], '\n');

      hs::NpyArray array = hs::readNpy(file);
      EXPECT_EQ(array.type, type);
      EXPECT_EQ(array.shape, shape);
      EXPECT_EQ(array.data, data);
    }
  }
}

TEST_F(Npy, HeaderText) {
  std::string header = hs::npyHeader(hs::NpyType::kFloat32, {2, 3, 3});
  ASSERT_EQ(header.size() % 64, 0u);
  EXPECT_EQ(header.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
  EXPECT_EQ(static_cast<unsigned char>(header[8]) |
                (static_cast<size_t>(static_cast<unsigned char>(header[9])) << 8),
            header.size() - 10);
  const std::string kDict = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 3), }";
  EXPECT_EQ(header.substr(10, kDict.size()), kDict);
  EXPECT_EQ(header.back(), '\n');
  // Space padding only between the dict and the final newline.
  EXPECT_EQ(header.find_first_not_of(' ', 10 + kDict.size()), header.size() - 1);

  EXPECT_NE(hs::npyHeader(hs::NpyType::kFloat64, {7}).find("'descr': '<f8'"), std::string::npos);
  EXPECT_NE(hs::npyHeader(hs::NpyType::kFloat64, {7}).find("'shape': (7,)"), std::string::npos);
  EXPECT_NE(hs::npyHeader(hs::NpyType::kInt32, {}).find("'descr': '<i4'"), std::string::npos);
  EXPECT_NE(hs::npyHeader(hs::NpyType::kInt32, {}).find("'shape': ()"), std::string::npos);
  EXPECT_NE(hs::npyHeader(hs::NpyType::kInt32, {4, 0}).find("'shape': (4, 0)"), std::string::npos);
}

// An npy file the way another writer might lay it out (key order, version 2.0, spacing).
std::string handNpy(const std::string& dict, int major, const std::string& data) {
  std::string header = dict + "\n";
  std::string out("\x93NUMPY", 6);
  out += static_cast<char>(major);
  out += '\0';
  for (int b = 0; b < (major == 1 ? 2 : 4); ++b)
    out += static_cast<char>((header.size() >> (8 * b)) & 0xff);
  return out + header + data;
}

TEST_F(Npy, ReadsOtherLayouts) {
  std::string file = path("other.npy");
  int32_t values[2] = {-5, 70000};
  std::string data(reinterpret_cast<const char*>(values), sizeof(values));
  spit(file, handNpy("{\"shape\":(2,),\"fortran_order\":False,\"descr\":\"<i4\"}", 2, data));
  hs::NpyArray array = hs::readNpy(file);
  EXPECT_EQ(array.type, hs::NpyType::kInt32);
  EXPECT_EQ(array.shape, (std::vector<size_t>{2}));
  EXPECT_EQ(std::string(array.data.begin(), array.data.end()), data);
}

TEST_F(Npy, CorruptInputsThrowNamingTheFile) {
  std::vector<float> values(18, 1.5f);
  std::string file = path("good.npy");
  hs::writeNpy(file, hs::NpyType::kFloat32, {2, 3, 3}, values.data());
  std::string good = slurp(file);
  std::string bad = path("bad.npy");

  spit(bad, "\x93NUMPX" + good.substr(6));
  expectError([&] { hs::readNpy(bad); }, bad, "magic");
  spit(bad, good.substr(0, good.size() - 1));
  expectError([&] { hs::readNpy(bad); }, bad, "truncated");
  spit(bad, good.substr(0, 30));
  expectError([&] { hs::readNpy(bad); }, bad, "truncated");
  spit(bad, good + "x");
  expectError([&] { hs::readNpy(bad); }, bad, "trailing");
  std::string v3 = good;
  v3[6] = 3;
  spit(bad, v3);
  expectError([&] { hs::readNpy(bad); }, bad, "version");

  std::string data(reinterpret_cast<const char*>(values.data()), 8);
  spit(bad, handNpy("{'descr': '<f4', 'fortran_order': True, 'shape': (2,), }", 1, data));
  expectError([&] { hs::readNpy(bad); }, bad, "fortran");
  spit(bad, handNpy("{'descr': '>f4', 'fortran_order': False, 'shape': (2,), }", 1, data));
  expectError([&] { hs::readNpy(bad); }, bad, "big-endian");
  spit(bad, handNpy("{'descr': '<u2', 'fortran_order': False, 'shape': (4,), }", 1, data));
  expectError([&] { hs::readNpy(bad); }, bad, "dtype");
  spit(bad, handNpy("{'descr': '<f4', 'shape': (2,), }", 1, data));
  expectError([&] { hs::readNpy(bad); }, bad, "fortran_order");
  spit(bad, handNpy("{'descr': '<f4', 'fortran_order': False, 'shape': (2, -1), }", 1, data));
  expectError([&] { hs::readNpy(bad); }, bad, "shape");
}

} // namespace
