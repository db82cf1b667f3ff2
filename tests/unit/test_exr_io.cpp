#include "host/io/exr_io.h"
#include "tests/test_support.h"

#include "host/eval/posed_mesh.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/util/error.h"

#include <ImfChannelList.h>
#include <ImfCompressionAttribute.h>
#include <ImfDoubleAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfMatrixAttribute.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>
#include <ImfThreading.h>

#include <Imath/ImathBox.h>
#include <Imath/half.h>

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <unistd.h>
#include <vector>

namespace {

constexpr hs::ExrCodec kAllCodecs[] = {hs::ExrCodec::kNone, hs::ExrCodec::kRle, hs::ExrCodec::kZips,
                                       hs::ExrCodec::kZip, hs::ExrCodec::kPiz};
const char* const kCodecNames[] = {"none", "rle", "zips", "zip", "piz"};
constexpr Imf::Compression kCompressions[] = {Imf::NO_COMPRESSION, Imf::RLE_COMPRESSION,
                                              Imf::ZIPS_COMPRESSION, Imf::ZIP_COMPRESSION,
                                              Imf::PIZ_COMPRESSION};

Imf::Compression compressionOf(hs::ExrCodec codec) {
  for (int k = 0; k < 5; ++k)
    if (kAllCodecs[k] == codec) return kCompressions[k];
  ADD_FAILURE() << "unknown codec";
  return Imf::NUM_COMPRESSION_METHODS;
}

uint32_t bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return u;
}

// Odd, non-square size; an elliptical "hand" with awkward depth values, unit normals with both
// signs, several parts; +inf / 0 / 0 background.
hs::RasterMaps testMaps(int w = 37, int h = 23) {
  // Filled by hand (not RasterMaps::resize): this test depends on nothing but the writer.
  hs::RasterMaps maps;
  maps.width = w;
  maps.height = h;
  const float inf = std::numeric_limits<float>::infinity();
  maps.depth.assign(size_t(w) * size_t(h), inf);
  maps.normal.assign(3 * size_t(w) * size_t(h), 0.f);
  maps.part.assign(size_t(w) * size_t(h), 0u);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * size_t(w) + size_t(x);
      const double u = (x + 0.5 - w / 2.0) / (0.4 * w), v = (y + 0.5 - h / 2.0) / (0.4 * h);
      const bool inside = u * u + v * v < 1.0;
      maps.depth[i] = inside ? float(300.0 + 17.3 * u * u - 5.1 * v + 1e-3 * x) : inf;
      float n[3] = {0, 0, 0};
      if (inside) {
        const double nx = -0.7 * u, ny = 0.3 * v - 0.1, nz = -1.0;
        const double len = std::sqrt(nx * nx + ny * ny + nz * nz);
        n[0] = float(nx / len), n[1] = float(ny / len), n[2] = float(nz / len);
      }
      for (int c = 0; c < 3; ++c) maps.normal[3 * i + size_t(c)] = n[c];
      maps.part[i] = inside ? 1u + uint32_t((x / 7 + y / 5) % 6) : 0u;
    }
  maps.part[0] = 4000000000u; // exercises the full 32 bits of UINT
  return maps;
}

hs::Camera testCamera() {
  hs::Camera cam;
  cam.name = "test";
  cam.fx = 512.25;
  cam.fy = 511.125;
  cam.cx = 18.5;
  cam.cy = 11.0625;
  cam.width = 37;
  cam.height = 23;
  for (int k = 0; k < 16; ++k) cam.camera_from_hand[size_t(k)] = 0.1 * k + 1.0 / 3.0;
  return cam;
}

hs::ExrPoseInfo testInfo() {
  hs::ExrPoseInfo info;
  info.pose_index = 1234567;
  info.pose_id = "grasp/00042";
  info.profile = "default";
  info.view = "palm";
  return info;
}

std::map<std::string, Imf::PixelType> channelTypes(const Imf::Header& header) {
  std::map<std::string, Imf::PixelType> out;
  for (auto it = header.channels().begin(); it != header.channels().end(); ++it)
    out[it.name()] = it.channel().type;
  return out;
}

template <class T> const T& attr(const Imf::Header& header, const std::string& name) {
  const auto* a = header.findTypedAttribute<Imf::TypedAttribute<T>>(name);
  if (!a) {
    ADD_FAILURE() << "missing or mistyped attribute " << name;
    static const T kEmpty{};
    return kEmpty;
  }
  return a->value();
}

class Exr : public ::testing::Test {
protected:
  std::string path(const std::string& name) const { return tmp_.file(name); }
  std::set<std::string> listing(const std::string& dir) const {
    std::set<std::string> out;
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
      out.insert(std::filesystem::relative(e.path(), dir).string());
    return out;
  }

  // Reads a map file back with OpenEXR's own API and checks it against what was written.
  static void checkMaps(const std::string& file, const hs::RasterMaps& maps, const hs::Camera& cam,
                        const hs::ExrPoseInfo& info, Imf::Compression compression,
                        bool float_normals) {
    Imf::InputFile in(file.c_str());
    const Imf::Header& header = in.header();
    const Imf::PixelType nt = float_normals ? Imf::FLOAT : Imf::HALF;
    const std::map<std::string, Imf::PixelType> expected = {
        {"Z", Imf::FLOAT}, {"N.X", nt}, {"N.Y", nt}, {"N.Z", nt}, {"part", Imf::UINT}};
    EXPECT_EQ(channelTypes(header), expected);
    EXPECT_EQ(header.compression(), compression);
    const Imath::Box2i dw = header.dataWindow();
    ASSERT_EQ(dw.min.x, 0);
    ASSERT_EQ(dw.min.y, 0);
    ASSERT_EQ(dw.max.x + 1, maps.width);
    ASSERT_EQ(dw.max.y + 1, maps.height);

    const size_t w = size_t(maps.width), pixels = w * size_t(maps.height);
    std::vector<float> z(pixels), nf(3 * pixels);
    std::vector<Imath::half> nh(3 * pixels);
    std::vector<uint32_t> part(pixels);
    Imf::FrameBuffer fb;
    fb.insert("Z", Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(z.data()), 4, 4 * w));
    fb.insert("part", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(part.data()), 4, 4 * w));
    const char* names[3] = {"N.X", "N.Y", "N.Z"};
    for (int c = 0; c < 3; ++c) {
      if (float_normals)
        fb.insert(names[c],
                  Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(nf.data() + c), 12, 12 * w));
      else
        fb.insert(names[c],
                  Imf::Slice(Imf::HALF, reinterpret_cast<char*>(nh.data() + c), 6, 6 * w));
    }
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);

    size_t bad = 0;
    for (size_t i = 0; i < pixels; ++i) {
      bad += bits(z[i]) != bits(maps.depth[i]);
      bad += part[i] != maps.part[i];
      for (size_t c = 0; c < 3; ++c) {
        const float want = maps.normal[3 * i + c];
        if (float_normals)
          bad += bits(nf[3 * i + c]) != bits(want);
        else
          bad += nh[3 * i + c].bits() != Imath::half(want).bits();
      }
    }
    EXPECT_EQ(bad, 0u) << file;

    EXPECT_EQ(attr<double>(header, "handsynth:fx"), cam.fx);
    EXPECT_EQ(attr<double>(header, "handsynth:fy"), cam.fy);
    EXPECT_EQ(attr<double>(header, "handsynth:cx"), cam.cx);
    EXPECT_EQ(attr<double>(header, "handsynth:cy"), cam.cy);
    const Imath::M44d& m = attr<Imath::M44d>(header, "handsynth:camera_from_hand");
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c)
        EXPECT_EQ(m[r][c], cam.camera_from_hand[size_t(r * 4 + c)]) << r << "," << c;
    EXPECT_EQ(attr<int>(header, "handsynth:pose_index"), int(info.pose_index));
    EXPECT_EQ(attr<std::string>(header, "handsynth:pose_id"), info.pose_id);
    EXPECT_EQ(attr<std::string>(header, "handsynth:profile"), info.profile);
    EXPECT_EQ(attr<std::string>(header, "handsynth:view"), info.view);
    EXPECT_EQ(attr<std::string>(header, "handsynth:units"), "mm");
    EXPECT_EQ(attr<std::string>(header, "handsynth:depth"),
              "camera-space z along the optical axis, +inf background");
    EXPECT_EQ(attr<std::string>(header, "handsynth:normals"),
              "unit, camera space: x right, y down, z forward");
    ASSERT_TRUE(Imf::hasComments(header));
    EXPECT_FALSE(Imf::comments(header).empty());
  }

  hs_test::TempDir tmp_;
  const std::string& dir_ = tmp_.path();
};

TEST_F(Exr, CodecNamesRoundTrip) {
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(hs::parseExrCodec(kCodecNames[k]), kAllCodecs[k]);
    EXPECT_STREQ(hs::exrCodecName(kAllCodecs[k]), kCodecNames[k]);
  }
}

TEST_F(Exr, LossyAndUnknownCodecsRejected) {
  for (const char* name : {"pxr24", "b44", "b44a", "dwaa", "dwab", "", "ZIP", "zlib"}) {
    try {
      hs::parseExrCodec(name);
      ADD_FAILURE() << "accepted " << name;
    } catch (const hs::Error& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find("none, rle, zips, zip, piz"), std::string::npos) << msg;
      if (*name) {
        EXPECT_NE(msg.find(name), std::string::npos) << msg;
      }
    }
  }
}

TEST_F(Exr, MapsRoundTripHalfNormals) {
  const hs::RasterMaps maps = testMaps();
  const std::string file = path("maps.exr");
  hs::writeMapsExr(file, maps, testCamera(), testInfo(), hs::kDefaultExrCodec, false);
  checkMaps(file, maps, testCamera(), testInfo(), compressionOf(hs::kDefaultExrCodec), false);
  EXPECT_EQ(listing(dir_), std::set<std::string>{"maps.exr"});
  EXPECT_EQ(Imf::globalThreadCount(), 0); // writers switch OpenEXR's pool off
}

TEST_F(Exr, EveryCodecIsLossless) {
  const hs::RasterMaps maps = testMaps(64, 48);
  for (int k = 0; k < 5; ++k)
    for (bool float_normals : {false, true}) {
      SCOPED_TRACE(std::string(kCodecNames[k]) + (float_normals ? " float" : " half"));
      const std::string file =
          path(std::string(kCodecNames[k]) + (float_normals ? "_f" : "_h") + ".exr");
      hs::writeMapsExr(file, maps, testCamera(), testInfo(), kAllCodecs[k], float_normals);
      checkMaps(file, maps, testCamera(), testInfo(), kCompressions[k], float_normals);
    }
  EXPECT_EQ(listing(dir_).size(), 10u); // no temporaries left
}

TEST_F(Exr, DepthOnlyFileHoldsZAsChannelY) {
  const hs::RasterMaps maps = testMaps(64, 48);
  const hs::Camera cam = testCamera();
  for (int k = 0; k < 5; ++k) {
    SCOPED_TRACE(kCodecNames[k]);
    const std::string file = path(std::string(kCodecNames[k]) + "_depth.exr");
    hs::writeDepthExr(file, maps, cam, testInfo(), kAllCodecs[k]);
    Imf::InputFile in(file.c_str());
    const Imf::Header& header = in.header();
    EXPECT_EQ(channelTypes(header), (std::map<std::string, Imf::PixelType>{{"Y", Imf::FLOAT}}));
    EXPECT_EQ(header.compression(), kCompressions[k]);
    const Imath::Box2i dw = header.dataWindow();
    ASSERT_EQ(dw.max.x + 1, maps.width);
    ASSERT_EQ(dw.max.y + 1, maps.height);
    std::vector<float> y(maps.depth.size());
    Imf::FrameBuffer fb;
    fb.insert("Y",
              Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(y.data()), 4, 4 * size_t(maps.width)));
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
    size_t bad = 0;
    for (size_t i = 0; i < y.size(); ++i) bad += bits(y[i]) != bits(maps.depth[i]);
    EXPECT_EQ(bad, 0u);
    EXPECT_EQ(attr<double>(header, "handsynth:fx"), cam.fx);
    EXPECT_EQ(attr<double>(header, "handsynth:cy"), cam.cy);
    const Imath::M44d& m = attr<Imath::M44d>(header, "handsynth:camera_from_hand");
    EXPECT_EQ(m[1][3], cam.camera_from_hand[7]);
    EXPECT_EQ(attr<int>(header, "handsynth:pose_index"), int(testInfo().pose_index));
    EXPECT_EQ(attr<std::string>(header, "handsynth:view"), testInfo().view);
    EXPECT_EQ(attr<std::string>(header, "handsynth:units"), "mm");
    EXPECT_TRUE(header.find("handsynth:normals") == header.end());
  }
  EXPECT_EQ(listing(dir_).size(), 5u); // no temporaries left
}

TEST_F(Exr, OverwritesAnExistingFile) {
  hs::RasterMaps maps = testMaps();
  const std::string file = path("maps.exr");
  hs::writeMapsExr(file, maps, testCamera(), testInfo(), hs::ExrCodec::kZip, false);
  maps.depth[100] = 123.25f;
  hs::writeMapsExr(file, maps, testCamera(), testInfo(), hs::ExrCodec::kPiz, true);
  checkMaps(file, maps, testCamera(), testInfo(), Imf::PIZ_COMPRESSION, true);
  EXPECT_EQ(listing(dir_), std::set<std::string>{"maps.exr"});
}

TEST_F(Exr, ParallelWritesAreIndependent) {
  const hs::RasterMaps maps = testMaps();
  constexpr int kFiles = 32;
  tbb::parallel_for(0, kFiles, [&](int i) {
    hs::ExrPoseInfo info = testInfo();
    info.pose_index = size_t(i);
    hs::writeMapsExr(path("p" + std::to_string(i) + ".exr"), maps, testCamera(), info,
                     kAllCodecs[i % 5], i % 2 == 1);
  });
  for (int i = 0; i < kFiles; ++i) {
    hs::ExrPoseInfo info = testInfo();
    info.pose_index = size_t(i);
    checkMaps(path("p" + std::to_string(i) + ".exr"), maps, testCamera(), info,
              kCompressions[i % 5], i % 2 == 1);
  }
  EXPECT_EQ(listing(dir_).size(), size_t(kFiles));
}

TEST_F(Exr, UnwritablePathsThrowNamingTheFile) {
  const hs::RasterMaps maps = testMaps();
  { std::ofstream(path("regular")) << "x"; }
  for (const std::string& file : {path("missing/maps.exr"), path("regular/maps.exr")}) {
    SCOPED_TRACE(file);
    try {
      hs::writeMapsExr(file, maps, testCamera(), testInfo(), hs::ExrCodec::kZips, false);
      ADD_FAILURE() << "no error";
    } catch (const hs::Error& e) {
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    }
  }
  std::filesystem::create_directory(path("geo"));
  std::filesystem::permissions(path("geo"), std::filesystem::perms::owner_read |
                                                std::filesystem::perms::owner_exec);
  if (::access(path("geo").c_str(), W_OK) != 0) { // root ignores the mode bits
    const std::string file = path("geo/maps.exr");
    EXPECT_THROW(hs::writeMapsExr(file, maps, testCamera(), testInfo(), hs::ExrCodec::kZips, false),
                 hs::Error);
  }
  std::filesystem::permissions(path("geo"), std::filesystem::perms::owner_all);
  EXPECT_EQ(listing(dir_), (std::set<std::string>{"regular", "geo"}));
}

TEST_F(Exr, GeometryImageReproducesTheMesh) {
  for (bool forearm : {true, false}) {
    SCOPED_TRACE(forearm ? "default" : "default without forearm");
    hs::HandProfile prof = hs::loadProfile("default");
    if (!forearm) prof.rig.forearm_length = 0.0f;
    const hs::Topology topo = hs::buildTopology(4, prof.rig);
    const hs::PosedBatch hand = hs::posedMesh(prof, topo, prof.rest.data());
    const std::vector<float>&pos = hand.positions, &nrm = hand.normals;

    hs::ExrPoseInfo info = testInfo();
    info.view = "";
    for (int k = 0; k < 5; ++k) {
      SCOPED_TRACE(kCodecNames[k]);
      const std::string file = path(std::string("geo_") + kCodecNames[k] + ".exr");
      hs::writeGeometryImageExr(file, topo, pos.data(), nrm.data(), info, kAllCodecs[k]);

      Imf::InputFile in(file.c_str());
      const Imf::Header& header = in.header();
      const std::map<std::string, Imf::PixelType> expected = {
          {"P.X", Imf::FLOAT}, {"P.Y", Imf::FLOAT}, {"P.Z", Imf::FLOAT}, {"N.X", Imf::FLOAT},
          {"N.Y", Imf::FLOAT}, {"N.Z", Imf::FLOAT}, {"part", Imf::UINT}};
      EXPECT_EQ(channelTypes(header), expected);
      EXPECT_EQ(header.compression(), kCompressions[k]);
      const int g = topo.grid;
      const Imath::Box2i dw = header.dataWindow();
      ASSERT_EQ(dw.min.x, 0);
      ASSERT_EQ(dw.min.y, 0);
      // The default profile's 80 patches: 8 full block rows; without its forearm, 72: the last row
      // is 2 patches long and the rest of it NaN with part 0.
      const int patches = int(topo.patches.size()), rows = (patches + 9) / 10;
      ASSERT_EQ(patches, forearm ? 80 : 72);
      ASSERT_EQ(dw.max.x + 1, 10 * g);
      ASSERT_EQ(dw.max.y + 1, rows * g);
      const size_t w = size_t(10 * g), pixels = w * size_t(rows * g);

      std::vector<float> ch[6];
      std::vector<uint32_t> part(pixels);
      const char* names[6] = {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z"};
      Imf::FrameBuffer fb;
      for (int c = 0; c < 6; ++c) {
        ch[c].resize(pixels);
        fb.insert(names[c],
                  Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(ch[c].data()), 4, 4 * w));
      }
      fb.insert("part", Imf::Slice(Imf::UINT, reinterpret_cast<char*>(part.data()), 4, 4 * w));
      in.setFrameBuffer(fb);
      in.readPixels(dw.min.y, dw.max.y);

      // Inverse of the documented atlas: vertex (p, a, b) at pixel (p%10*g + b, p/10*g + a).
      size_t bad = 0;
      for (int p = 0; p < rows * 10; ++p)
        for (int a = 0; a < g; ++a)
          for (int b = 0; b < g; ++b) {
            const size_t px = size_t(p / 10 * g + a) * w + size_t(p % 10 * g + b);
            if (p >= patches) { // past the last patch
              for (int c = 0; c < 6; ++c) bad += !std::isnan(ch[c][px]);
              bad += part[px] != 0;
              continue;
            }
            const size_t v = size_t(p) * size_t(g * g) + size_t(a * g + b);
            for (int c = 0; c < 3; ++c) {
              bad += bits(ch[c][px]) != bits(pos[3 * v + size_t(c)]);
              bad += bits(ch[3 + c][px]) != bits(nrm[3 * v + size_t(c)]);
            }
            bad += part[px] != topo.part_ids[v];
          }
      EXPECT_EQ(bad, 0u);

      EXPECT_EQ(attr<int>(header, "handsynth:tess"), 4);
      EXPECT_FALSE(attr<std::string>(header, "handsynth:atlas").empty());
      EXPECT_EQ(attr<int>(header, "handsynth:pose_index"), int(info.pose_index));
      EXPECT_EQ(attr<std::string>(header, "handsynth:pose_id"), info.pose_id);
      EXPECT_EQ(attr<std::string>(header, "handsynth:profile"), info.profile);
      EXPECT_EQ(attr<std::string>(header, "handsynth:view"), info.view);
      EXPECT_EQ(attr<std::string>(header, "handsynth:units"), "mm");
    }
  }
  EXPECT_EQ(listing(dir_).size(), 5u);
}

TEST_F(Exr, GeometryImageUnwritablePathThrows) {
  const hs::Topology topo = hs_test::defaultTopology(2);
  std::vector<float> pos(3 * topo.vertex_count, 1.f), nrm(3 * topo.vertex_count, 0.f);
  const std::string file = path("missing/geo.exr");
  try {
    hs::writeGeometryImageExr(file, topo, pos.data(), nrm.data(), testInfo(), hs::kDefaultExrCodec);
    ADD_FAILURE() << "no error";
  } catch (const hs::Error& e) {
    EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
  }
  EXPECT_TRUE(listing(dir_).empty());
}

} // namespace

namespace {

// hs::readExr reads back what hs::writeMapsExr wrote: channels, types and attributes.
TEST(ExrRead, ReadsBackWhatTheMapWriterWrote) {
  hs_test::TempDir dir;
  hs::RasterMaps maps;
  maps.resize(5, 3);
  for (size_t p = 0; p < 15; ++p) {
    maps.depth[p] = p % 4 == 0 ? INFINITY : 100.0f + float(p) * 0.125f;
    maps.normal[p * 3 + 2] = p % 4 == 0 ? 0.0f : 1.0f;
    maps.part[p] = uint32_t(p % 4 ? p : 0);
  }
  const hs::Camera cam = hs::presetCamera("palm", 5, 3);
  const std::string path = dir.file("m.exr");
  hs::writeMapsExr(path, maps, cam, {7, "id7", "default", "palm"}, hs::ExrCodec::kZip, false);
  const hs::ExrImage image = hs::readExr(path);
  EXPECT_EQ(image.width, 5);
  EXPECT_EQ(image.height, 3);
  bool z = false, part = false, nz = false;
  for (const hs::ExrChannel& c : image.channels) {
    if (c.name == "Z") {
      z = true;
      ASSERT_EQ(c.type, hs::ExrChannel::Type::kFloat);
      EXPECT_EQ(std::memcmp(c.floats.data(), maps.depth.data(), 15 * sizeof(float)), 0);
    } else if (c.name == "part") {
      part = true;
      ASSERT_EQ(c.type, hs::ExrChannel::Type::kUint);
      EXPECT_EQ(c.uints, maps.part);
    } else if (c.name == "N.Z") {
      nz = true;
      ASSERT_EQ(c.type, hs::ExrChannel::Type::kHalf);
      for (size_t p = 0; p < 15; ++p) EXPECT_EQ(c.halves[p], p % 4 == 0 ? 0x0000 : 0x3c00) << p;
    }
  }
  EXPECT_TRUE(z && part && nz);
  bool fx = false, matrix = false, id = false;
  for (const hs::ExrAttribute& a : image.attributes) {
    if (a.name == "handsynth:fx")
      fx = a.kind == hs::ExrAttribute::Kind::kDouble && a.numbers[0] == cam.fx;
    if (a.name == "handsynth:pose_id")
      id = a.kind == hs::ExrAttribute::Kind::kString && a.text == "id7";
    if (a.name == "handsynth:camera_from_hand") {
      matrix = a.kind == hs::ExrAttribute::Kind::kMatrix &&
               std::vector<double>(a.numbers) ==
                   std::vector<double>(cam.camera_from_hand.begin(), cam.camera_from_hand.end());
    }
  }
  EXPECT_TRUE(fx && matrix && id);
  hs_test::writeBytes(dir.file("bad.exr"), "not an exr");
  EXPECT_THROW(hs::readExr(dir.file("bad.exr")), hs::Error);
}

} // namespace
