#include "host/io/exr_io.h"

#include "host/util/error.h"
#include "host/util/file_util.h"
#include "host/util/names.h"
#include "kernels/hand_model.h"

#include <Iex.h>
#include <ImfChannelList.h>
#include <ImfDoubleAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfIO.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfMatrixAttribute.h>
#include <ImfOutputFile.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>

#include <Imath/ImathBox.h>
#include <Imath/ImathMatrix.h>
#include <Imath/half.h>

#include <algorithm>
#include <cassert>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <mutex>
#include <vector>

namespace hs {

namespace {

struct CodecName {
  const char* name;
  ExrCodec codec;
  Imf::Compression compression;
};

constexpr CodecName kCodecs[] = {
    {"none", ExrCodec::kNone, Imf::NO_COMPRESSION},   {"rle", ExrCodec::kRle, Imf::RLE_COMPRESSION},
    {"zips", ExrCodec::kZips, Imf::ZIPS_COMPRESSION}, {"zip", ExrCodec::kZip, Imf::ZIP_COMPRESSION},
    {"piz", ExrCodec::kPiz, Imf::PIZ_COMPRESSION},
};

Imf::Compression toCompression(ExrCodec codec) {
  for (const CodecName& c : kCodecs)
    if (c.codec == codec) return c.compression;
  assert(false && "unknown ExrCodec");
  return Imf::ZIPS_COMPRESSION;
}

// OpenEXR seeks back to patch the line-offset table, so the file is encoded into memory and then
// written through AtomicFile (temporary + rename, full-disk errors, never a partial file). The
// buffer is per thread and keeps its capacity: fresh pages per file (page faults, zero fill)
// cost more than the encoding itself for the fast codecs.
class MemoryOStream : public Imf::OStream {
public:
  MemoryOStream(const std::string& path, std::vector<char>& buffer)
      : Imf::OStream(path.c_str()), buffer_(buffer) {}

  void write(const char c[], int n) override {
    const size_t end = pos_ + size_t(n);
    if (end > buffer_.size()) buffer_.resize(std::max(end, 2 * buffer_.size()));
    std::memcpy(buffer_.data() + pos_, c, size_t(n));
    pos_ = end;
    size_ = std::max(size_, end);
  }
  uint64_t tellp() override { return pos_; }
  void seekp(uint64_t pos) override { pos_ = size_t(pos); }

  const char* data() const { return buffer_.data(); }
  size_t size() const { return size_; }

private:
  std::vector<char>& buffer_; // size() is the capacity in use; size_ the bytes written
  size_t pos_ = 0, size_ = 0;
};

// Per-thread scratch that survives calls, dropped after an unusually large image so a single
// 8k map does not pin hundreds of MB in every worker.
constexpr size_t kKeepScratchBytes = size_t(32) << 20;

template <class T> void trimScratch(std::vector<T>& v) {
  if (v.capacity() * sizeof(T) > kKeepScratchBytes) std::vector<T>().swap(v);
}

constexpr const char* kPrefix = "handsynth:";

std::string attrName(const char* name) {
  return std::string(kPrefix) + name;
}

void addPoseInfo(Imf::Header& header, const std::string& path, const ExrPoseInfo& info) {
  if (info.pose_index > size_t(INT_MAX))
    throw Error(path + ": pose index " + std::to_string(info.pose_index) +
                " does not fit the EXR int attribute handsynth:pose_index");
  header.insert(attrName("pose_index"), Imf::IntAttribute(int(info.pose_index)));
  header.insert(attrName("pose_id"), Imf::StringAttribute(info.pose_id));
  header.insert(attrName("profile"), Imf::StringAttribute(info.profile));
  header.insert(attrName("view"), Imf::StringAttribute(info.view));
  header.insert(attrName("units"), Imf::StringAttribute("mm"));
}

// Encode with the frame buffer's slices, then commit the bytes to `path` atomically. Every
// failure (OpenEXR's included) becomes an hs::Error naming the file; no temporary is left.
void writeExr(const std::string& path, const Imf::Header& header, const Imf::FrameBuffer& fb,
              int height) {
  AtomicFile file(path); // first: a missing directory fails before any encoding work
  thread_local std::vector<char> buffer;
  MemoryOStream stream(path, buffer);
  try {
    Imf::OutputFile out(stream, header, 0); // 0: encode on the calling thread
    out.setFrameBuffer(fb);
    out.writePixels(height);
  } catch (const Iex::BaseExc& e) {
    trimScratch(buffer);
    throw Error(path + ": EXR write failed: " + e.what());
  } catch (const std::exception& e) {
    trimScratch(buffer);
    throw Error(path + ": EXR write failed: " + e.what());
  }
  // OutputFile's destructor has completed the file (offset table) in memory by now.
  file.write(stream.data(), stream.size());
  trimScratch(buffer);
  file.commit();
}

// OpenEXR's output Slice takes a non-const base but only reads through it.
char* base(const void* p) {
  return const_cast<char*>(static_cast<const char*>(p));
}

} // namespace

const std::vector<std::string>& exrCodecNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const CodecName& c : kCodecs) out.push_back(c.name);
    return out;
  }();
  return names;
}

ExrCodec parseExrCodec(const std::string& name) {
  for (const CodecName& c : kCodecs)
    if (name == c.name) return c.codec;
  const std::string valid = joinNames(exrCodecNames());
  if (name == "pxr24")
    throw Error("EXR codec pxr24 rounds FLOAT channels (Z) to 24 bits; lossless codecs: " + valid);
  if (name == "b44" || name == "b44a" || name == "dwaa" || name == "dwab")
    throw Error("EXR codec " + name + " is lossy; lossless codecs: " + valid);
  throw Error("unknown EXR codec '" + name + "'; lossless codecs: " + valid);
}

const char* exrCodecName(ExrCodec codec) {
  for (const CodecName& c : kCodecs)
    if (c.codec == codec) return c.name;
  assert(false && "unknown ExrCodec");
  return "?";
}

namespace {

void checkZipLevel(int level) {
  if (level < 1 || level > 9)
    throw Error("EXR zip compression level " + std::to_string(level) + " outside 1..9");
}

// A view's header: the codec, the camera (handsynth:fx fy cx cy camera_from_hand), the pose and
// the depth's description.
Imf::Header viewHeader(const std::string& path, int w, int h, const Camera& camera,
                       const ExrPoseInfo& info, ExrCodec codec, int zip_level) {
  Imf::Header header(w, h);
  header.compression() = toCompression(codec);
  header.zipCompressionLevel() = zip_level;
  // Image size = data window; no separate width/height attributes.
  header.insert(attrName("fx"), Imf::DoubleAttribute(camera.fx));
  header.insert(attrName("fy"), Imf::DoubleAttribute(camera.fy));
  header.insert(attrName("cx"), Imf::DoubleAttribute(camera.cx));
  header.insert(attrName("cy"), Imf::DoubleAttribute(camera.cy));
  // attr[i][j] == camera_from_hand[i*4 + j]: the row-major matrix element for element. Imath's
  // M44d multiplies row vectors (v * M), so as an Imath matrix this is the transpose of the
  // transform; readers apply it as p_cam = attr * p_hand with column vectors.
  Imath::M44d m;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) m[i][j] = camera.camera_from_hand[size_t(i * 4 + j)];
  header.insert(attrName("camera_from_hand"), Imf::M44dAttribute(m));
  addPoseInfo(header, path, info);
  header.insert(attrName("depth"),
                Imf::StringAttribute("camera-space z along the optical axis, +inf background"));
  return header;
}

} // namespace

void writeMapsExr(const std::string& path, const RasterMaps& maps, const Camera& camera,
                  const ExrPoseInfo& info, ExrCodec codec, bool float_normals, int zip_level,
                  const float* sensor_depth, const uint32_t* amodal_part) {
  checkZipLevel(zip_level);
  const int w = maps.width, h = maps.height;
  assert(w > 0 && h > 0);
  const size_t pixels = size_t(w) * size_t(h);
  assert(maps.depth.size() == pixels && maps.part.size() == pixels &&
         maps.normal.size() == 3 * pixels);

  Imf::Header header = viewHeader(path, w, h, camera, info, codec, zip_level);
  header.insert(attrName("normals"),
                Imf::StringAttribute("unit, camera space: x right, y down, z forward"));
  Imf::addComments(header, "handsynth depth/normal/part map");

  const Imf::PixelType normal_type = float_normals ? Imf::FLOAT : Imf::HALF;
  Imf::ChannelList& channels = header.channels();
  channels.insert("Z", Imf::Channel(Imf::FLOAT));
  channels.insert("N.X", Imf::Channel(normal_type));
  channels.insert("N.Y", Imf::Channel(normal_type));
  channels.insert("N.Z", Imf::Channel(normal_type));
  channels.insert("part", Imf::Channel(Imf::UINT));
  if (sensor_depth) channels.insert("Z.sensor", Imf::Channel(Imf::FLOAT));
  if (amodal_part) channels.insert("part.amodal", Imf::Channel(Imf::UINT));

  // Z, part and FLOAT normals are read straight from the maps; HALF normals need a converted copy.
  Imf::FrameBuffer fb;
  fb.insert("Z", Imf::Slice(Imf::FLOAT, base(maps.depth.data()), sizeof(float),
                            sizeof(float) * size_t(w)));
  fb.insert("part", Imf::Slice(Imf::UINT, base(maps.part.data()), sizeof(uint32_t),
                               sizeof(uint32_t) * size_t(w)));
  if (sensor_depth)
    fb.insert("Z.sensor",
              Imf::Slice(Imf::FLOAT, base(sensor_depth), sizeof(float), sizeof(float) * size_t(w)));
  if (amodal_part)
    fb.insert("part.amodal", Imf::Slice(Imf::UINT, base(amodal_part), sizeof(uint32_t),
                                        sizeof(uint32_t) * size_t(w)));
  static const char* const kNormalNames[3] = {"N.X", "N.Y", "N.Z"};
  thread_local std::vector<Imath::half> half_normals; // reused: see MemoryOStream
  if (float_normals) {
    for (int c = 0; c < 3; ++c)
      fb.insert(kNormalNames[c], Imf::Slice(Imf::FLOAT, base(maps.normal.data() + c),
                                            3 * sizeof(float), 3 * sizeof(float) * size_t(w)));
  } else {
    half_normals.resize(3 * pixels);
    for (size_t i = 0; i < 3 * pixels; ++i) half_normals[i] = Imath::half(maps.normal[i]);
    for (int c = 0; c < 3; ++c)
      fb.insert(kNormalNames[c],
                Imf::Slice(Imf::HALF, base(half_normals.data() + c), 3 * sizeof(Imath::half),
                           3 * sizeof(Imath::half) * size_t(w)));
  }
  writeExr(path, header, fb, h);
  trimScratch(half_normals);
}

void writeDepthExr(const std::string& path, const RasterMaps& maps, const Camera& camera,
                   const ExrPoseInfo& info, ExrCodec codec, int zip_level) {
  checkZipLevel(zip_level);
  const int w = maps.width, h = maps.height;
  assert(w > 0 && h > 0 && maps.depth.size() == size_t(w) * size_t(h));
  Imf::Header header = viewHeader(path, w, h, camera, info, codec, zip_level);
  Imf::addComments(header, "handsynth depth map: channel Y holds the Z of the view's map file");
  // Y: the one channel name general readers (OpenCV, image viewers) take as a grey image.
  header.channels().insert("Y", Imf::Channel(Imf::FLOAT));
  Imf::FrameBuffer fb;
  fb.insert("Y", Imf::Slice(Imf::FLOAT, base(maps.depth.data()), sizeof(float),
                            sizeof(float) * size_t(w)));
  writeExr(path, header, fb, h);
}

void writeGeometryImageExr(const std::string& path, const Topology& topo, const float* positions,
                           const float* normals, const ExrPoseInfo& info, ExrCodec codec,
                           int zip_level) {
  checkZipLevel(zip_level);
  constexpr int kBlockColumns = 10;
  const int patches = int(topo.patches.size());
  const int block_rows = (patches + kBlockColumns - 1) / kBlockColumns;
  const int g = topo.grid;
  assert(g == topo.tess + 1 && topo.vertex_count == size_t(patches) * size_t(g * g));
  assert(topo.part_ids.size() == topo.vertex_count);
  const int w = kBlockColumns * g, h = block_rows * g;
  // Blocks past the last patch (when the patch count is not a multiple of 10): NaN, part 0.
  const size_t pixels = size_t(w) * size_t(h);

  // Interleaved P.xyz N.xyz per pixel, and part: the atlas order differs from vertex order.
  std::vector<float> pn(6 * pixels, std::numeric_limits<float>::quiet_NaN());
  std::vector<uint32_t> part(pixels, 0);
  for (int p = 0; p < patches; ++p) {
    const int x0 = (p % kBlockColumns) * g, y0 = (p / kBlockColumns) * g;
    for (int a = 0; a < g; ++a)
      for (int b = 0; b < g; ++b) {
        const size_t v = size_t(p) * size_t(g * g) + size_t(a * g + b);
        const size_t px = size_t(y0 + a) * size_t(w) + size_t(x0 + b);
        for (int c = 0; c < 3; ++c) {
          pn[6 * px + size_t(c)] = positions[3 * v + size_t(c)];
          pn[6 * px + 3 + size_t(c)] = normals[3 * v + size_t(c)];
        }
        part[px] = topo.part_ids[v];
      }
  }

  Imf::Header header(w, h);
  header.compression() = toCompression(codec);
  header.zipCompressionLevel() = zip_level;
  addPoseInfo(header, path, info);
  header.insert(attrName("tess"), Imf::IntAttribute(topo.tess));
  header.insert(attrName("atlas"),
                Imf::StringAttribute(
                    "patch p is the (T+1)x(T+1) block at block column p % 10, block row p / 10; "
                    "pixel (x, y) in a block = grid column b (u), row a (v); vertex index "
                    "p*(T+1)^2 + a*(T+1) + b"));
  header.insert(attrName("normals"), Imf::StringAttribute("unit, hand space"));
  Imf::addComments(header, "handsynth geometry image (hand space, mm)");

  static const char* const kNames[6] = {"P.X", "P.Y", "P.Z", "N.X", "N.Y", "N.Z"};
  Imf::FrameBuffer fb;
  for (int c = 0; c < 6; ++c) {
    header.channels().insert(kNames[c], Imf::Channel(Imf::FLOAT));
    fb.insert(kNames[c], Imf::Slice(Imf::FLOAT, base(pn.data() + c), 6 * sizeof(float),
                                    6 * sizeof(float) * size_t(w)));
  }
  header.channels().insert("part", Imf::Channel(Imf::UINT));
  fb.insert("part", Imf::Slice(Imf::UINT, base(part.data()), sizeof(uint32_t),
                               sizeof(uint32_t) * size_t(w)));
  writeExr(path, header, fb, h);
}

ExrImage readExr(const std::string& path) {
  try {
    Imf::InputFile in(path.c_str());
    const Imf::Header& header = in.header();
    const Imath::Box2i dw = header.dataWindow();
    ExrImage image;
    image.width = dw.max.x - dw.min.x + 1;
    image.height = dw.max.y - dw.min.y + 1;
    const size_t pixels = size_t(image.width) * size_t(image.height);
    const size_t w = size_t(image.width);
    Imf::FrameBuffer frame;
    for (auto c = header.channels().begin(); c != header.channels().end(); ++c) {
      ExrChannel ch;
      ch.name = c.name();
      switch (c.channel().type) {
      case Imf::UINT:
        ch.type = ExrChannel::Type::kUint;
        ch.uints.resize(pixels);
        break;
      case Imf::HALF:
        ch.type = ExrChannel::Type::kHalf;
        ch.halves.resize(pixels);
        break;
      default:
        ch.type = ExrChannel::Type::kFloat;
        ch.floats.resize(pixels);
        break;
      }
      image.channels.push_back(std::move(ch));
    }
    // The buffers are final now (no more push_back): point the frame buffer at them.
    for (ExrChannel& ch : image.channels) {
      char* base = ch.type == ExrChannel::Type::kUint   ? reinterpret_cast<char*>(ch.uints.data())
                   : ch.type == ExrChannel::Type::kHalf ? reinterpret_cast<char*>(ch.halves.data())
                                                        : reinterpret_cast<char*>(ch.floats.data());
      const size_t size = ch.type == ExrChannel::Type::kHalf ? 2 : 4;
      const Imf::PixelType type = ch.type == ExrChannel::Type::kUint   ? Imf::UINT
                                  : ch.type == ExrChannel::Type::kHalf ? Imf::HALF
                                                                       : Imf::FLOAT;
      base -= (ptrdiff_t(dw.min.x) + ptrdiff_t(dw.min.y) * ptrdiff_t(w)) * ptrdiff_t(size);
      frame.insert(ch.name, Imf::Slice(type, base, size, size * w));
    }
    in.setFrameBuffer(frame);
    in.readPixels(dw.min.y, dw.max.y);
    for (auto a = header.begin(); a != header.end(); ++a) {
      ExrAttribute attr;
      attr.name = a.name();
      const Imf::Attribute& v = a.attribute();
      if (auto* d = dynamic_cast<const Imf::DoubleAttribute*>(&v)) {
        attr.kind = ExrAttribute::Kind::kDouble, attr.numbers = {d->value()};
      } else if (auto* f = dynamic_cast<const Imf::FloatAttribute*>(&v)) {
        attr.kind = ExrAttribute::Kind::kFloat, attr.numbers = {double(f->value())};
      } else if (auto* i = dynamic_cast<const Imf::IntAttribute*>(&v)) {
        attr.kind = ExrAttribute::Kind::kInt, attr.numbers = {double(i->value())};
      } else if (auto* s = dynamic_cast<const Imf::StringAttribute*>(&v)) {
        attr.kind = ExrAttribute::Kind::kString, attr.text = s->value();
      } else if (auto* m = dynamic_cast<const Imf::M44dAttribute*>(&v)) {
        attr.kind = ExrAttribute::Kind::kMatrix;
        for (int r = 0; r < 4; ++r)
          for (int c = 0; c < 4; ++c) attr.numbers.push_back(m->value()[r][c]);
      } else {
        attr.kind = ExrAttribute::Kind::kOther, attr.text = v.typeName();
      }
      image.attributes.push_back(std::move(attr));
    }
    return image;
  } catch (const std::exception& e) {
    throw Error(path + ": cannot read as OpenEXR: " + e.what());
  }
}

} // namespace hs
