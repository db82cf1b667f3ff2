// handsynth: OpenEXR output: per-view depth/normal/part maps and the mesh as a geometry image.
#pragma once

#include "host/camera.h"
#include "host/raster.h"
#include "host/topology.h"

#include <string>
#include <vector>

namespace hs {

// Lossless codecs by name: none, rle, zips, zip, piz, pxr24 (pxr24 is lossless for HALF and
// UINT but rounds FLOAT to 24 bits: we reject it for FLOAT channels -> error), b44/b44a/dwaa/dwab
// are lossy and rejected. Throws hs::Error listing the valid names.
enum class ExrCodec { kNone, kRle, kZips, kZip, kPiz };
ExrCodec parseExrCodec(const std::string& name);
const char* exrCodecName(ExrCodec codec);
constexpr ExrCodec kDefaultExrCodec = ExrCodec::kZips; // see README: measured speed and size

// What makes a map file self-describing (written as EXR header attributes).
struct ExrPoseInfo {
  size_t pose_index = 0;
  std::string pose_id;
  std::string profile; // hand profile name
  std::string view;    // camera name
};

// One multi-channel EXR: Z (FLOAT, mm, +inf background), N.X N.Y N.Z (HALF, or FLOAT when
// float_normals), part (UINT). Header attributes (all prefixed "handsynth:"): intrinsics
// (fx fy cx cy as a V4f... or as double attributes), camera_from_hand (M44d), pose_index (int),
// pose_id, profile, view, units ("mm"). Written under a temporary name and renamed (the file is
// complete or absent). Throws hs::Error naming the file on failure (OpenEXR exceptions caught).
void writeMapsExr(const std::string& path, const RasterMaps& maps, const Camera& camera,
                  const ExrPoseInfo& info, ExrCodec codec, bool float_normals);

// The tessellated mesh as an image: each patch's (T+1) x (T+1) grid is one block of pixels;
// blocks are laid out in a documented atlas (README): patch p at block column p % 10, block row
// p / 10, i.e. image width 10 (T+1), height 6 (T+1); pixel (x, y) inside a block = grid column b
// (u) and row a (v). Channels P.X P.Y P.Z N.X N.Y N.Z (FLOAT) and part (UINT).
void writeGeometryImageExr(const std::string& path, const Topology& topo, const float* positions,
                           const float* normals, const ExrPoseInfo& info, ExrCodec codec);

} // namespace hs
