// handsynth: OpenEXR output: per-view depth/normal/part maps and the mesh as a geometry image.
#pragma once

#include "host/model/topology.h"
#include "host/render/camera.h"
#include "host/render/raster.h"

#include <cstdint>
#include <string>
#include <vector>

namespace hs {

// Lossless codecs by name: none, rle, zips, zip, piz. pxr24 is rejected (it rounds FLOAT
// channels, and Z is FLOAT, to 24 bits), b44/b44a/dwaa/dwab are lossy and rejected. Throws
// hs::Error listing the valid names.
enum class ExrCodec { kNone, kRle, kZips, kZip, kPiz };
const std::vector<std::string>& exrCodecNames(); // the lossless ones, in enum order
ExrCodec parseExrCodec(const std::string& name);
const char* exrCodecName(ExrCodec codec);
// zip (zlib, 16-scanline blocks) is both faster and smaller than zips (one scanline per block)
// on 256x256 maps; see bench/bench_exr.cpp and README.
constexpr ExrCodec kDefaultExrCodec = ExrCodec::kZip;
// zlib's level for zip and zips (OpenEXR's own default is 4): level 3 writes the default job's
// maps 1.4-1.75x faster for 5.5% more bytes (docs/benchmarks.md).
constexpr int kDefaultExrZipLevel = 3;

// What makes a map file self-describing (written as EXR header attributes).
struct ExrPoseInfo {
  size_t pose_index = 0;
  std::string pose_id;
  std::string profile; // hand profile name
  std::string view;    // camera name
};

// One multi-channel scanline EXR: Z (FLOAT, mm, +inf background), N.X N.Y N.Z (HALF, or FLOAT
// when float_normals; 0 background), part (UINT, 0 background). The image size is the data
// window (0,0)-(width-1,height-1). Header attributes, all prefixed "handsynth:": fx fy cx cy
// (double), camera_from_hand (M44d, attr[i][j] == camera_from_hand[i*4 + j], i.e. the row-major
// matrix element for element; Imath's M44d convention is row vectors, so as an Imath transform
// it is the transpose: apply it as p_cam = attr * p_hand with column vectors), pose_index (int),
// pose_id, profile, view, units ("mm"), depth and normals (strings describing them); plus the
// standard "comments". Written under a temporary name and renamed (the file is complete or
// absent). Throws hs::Error naming the file on failure (OpenEXR exceptions caught).
//
// Thread-safe for distinct paths. Sets no process-wide state: the program sets OpenEXR's thread
// pool and the allocator once (host/job/process.h).
// zip_level: zlib's level (1..9) for zip and zips.
// sensor_depth (width x height, or null): a sensor's depth (host/sensor/sensor.h), written as
// one more FLOAT channel Z.sensor (mm, 0 = invalid).
// amodal_part (width x height, or null): the part map of the hand alone in a scene with an
// object (host/render/scene_object.h), one more UINT channel part.amodal.
void writeMapsExr(const std::string& path, const RasterMaps& maps, const Camera& camera,
                  const ExrPoseInfo& info, ExrCodec codec, bool float_normals,
                  int zip_level = kDefaultExrZipLevel, const float* sensor_depth = nullptr,
                  const uint32_t* amodal_part = nullptr);

// The depth alone, for readers that know only colour and grey channels (OpenCV's imread keeps
// R, G, B, A and Y and leaves others out): one FLOAT channel Y holding the maps' Z bit for bit
// (mm, +inf background), with writeMapsExr's header attributes except handsynth:normals.
void writeDepthExr(const std::string& path, const RasterMaps& maps, const Camera& camera,
                   const ExrPoseInfo& info, ExrCodec codec, int zip_level = kDefaultExrZipLevel);

// The tessellated mesh as an image: each patch's (T+1) x (T+1) grid is one block of pixels;
// blocks are laid out in a documented atlas (README): patch p at block column p % 10, block row
// p / 10, i.e. image width 10 (T+1), height 6 (T+1); pixel (x, y) inside a block = grid column b
// (u) and row a (v). Channels P.X P.Y P.Z N.X N.Y N.Z (FLOAT, hand space, mm) and part (UINT,
// topo.part_ids). Attributes: the ExrPoseInfo ones and units as for the maps, "handsynth:tess"
// (int) and "handsynth:atlas" (string stating this layout).
void writeGeometryImageExr(const std::string& path, const Topology& topo, const float* positions,
                           const float* normals, const ExrPoseInfo& info, ExrCodec codec,
                           int zip_level = kDefaultExrZipLevel);

// Reading back what the writers wrote (the Python module's reader, tests): every channel by
// name with its pixel type, and the header attributes of the kinds the writers use. Throws
// hs::Error naming the file when it cannot be read (OpenEXR exceptions caught).
struct ExrChannel {
  std::string name;
  enum class Type { kUint, kHalf, kFloat } type;
  std::vector<uint32_t> uints;  // kUint: width x height, row-major
  std::vector<uint16_t> halves; // kHalf: the raw IEEE half bits
  std::vector<float> floats;    // kFloat
};
struct ExrAttribute {
  std::string name;
  enum class Kind { kDouble, kFloat, kInt, kString, kMatrix, kOther } kind;
  std::vector<double> numbers; // kDouble, kFloat, kInt: one; kMatrix: 16, row by row
  std::string text;            // kString: the value; kOther: the attribute's type name
};
struct ExrImage {
  int width = 0, height = 0;
  std::vector<ExrChannel> channels;     // in the file's (alphabetical) order
  std::vector<ExrAttribute> attributes; // every header attribute
};
ExrImage readExr(const std::string& path);

} // namespace hs
