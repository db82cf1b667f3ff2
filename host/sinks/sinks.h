// handsynth: the output sinks and the one place that registers them (makeSinks). A new output
// format is one new sink file in host/sinks/ and one line in sinks.cpp.
#pragma once

#include "host/io/exr_io.h"
#include "host/sinks/output_sink.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace hs {

enum class MeshFormat { kPly, kObj, kNpy, kNone };
// "ply" | "obj" | "npy" | "none" (meshFormatNames(), in enum order); throws hs::Error naming the
// value and listing them otherwise.
const std::vector<std::string>& meshFormatNames();
MeshFormat parseMeshFormat(const std::string& name);

// Which outputs a run writes (docs/conventions.md "Outputs").
struct OutputOptions {
  MeshFormat mesh = MeshFormat::kPly;
  bool maps = true;         // maps/<index>_<camera>.exr
  bool depth_png16 = false; // maps/<index>_<camera>_depth.png (16-bit, kPng16DepthScaleMm)
  bool depth_exr = false;   // maps/<index>_<camera>_depth.exr (the depth alone, channel Y)
  // A sensor model's depth beside the clean one (host/sensor/sensor.h; set when the run's model
  // is not ideal): maps/<index>_<camera>_sensor.png (16-bit mm, 0 invalid) and the EXR map's
  // channel Z.sensor.
  bool sensor_depth = false;
  ExrCodec exr_codec = kDefaultExrCodec;
  int exr_zip_level = kDefaultExrZipLevel; // zlib level of zip / zips, 1..9
  bool float_normals = false;
  bool geometry_image = false;
  bool preview = false;            // previews/<index>.png, the first view
  bool preview_keypoints = false;  // previews/<index>_<camera>_keypoints.png, every view
  size_t contact_sheet_poses = 16; // first poses on previews/contact_sheet.png
  bool controlnets = false;
};

// `--maps`: "none", or a comma list of "exr", "png16", "depth-exr" (mapFormatNames(); each at
// most once) -> maps, depth_png16, depth_exr. Throws hs::Error naming the value otherwise.
const std::vector<std::string>& mapFormatNames();
void parseMapFormats(const std::string& list, OutputOptions& options);

// The sinks `options` asks for, in the order they run; the manifest is always last (it lists
// what the others wrote).
std::vector<std::unique_ptr<OutputSink>> makeSinks(const OutputOptions& options);

// One factory per sink (host/sinks/<name>_sink.cpp).
std::unique_ptr<OutputSink> makePlySink();
std::unique_ptr<OutputSink> makeObjSink();
std::unique_ptr<OutputSink> makeNpyBatchSink();
std::unique_ptr<OutputSink> makeControlNetSink();
std::unique_ptr<OutputSink> makeGeometryImageSink(ExrCodec codec, int zip_level);
std::unique_ptr<OutputSink> makeExrMapsSink(ExrCodec codec, bool float_normals, int zip_level);
std::unique_ptr<OutputSink> makeDepthExrSink(ExrCodec codec, int zip_level);
std::unique_ptr<OutputSink> makePreviewSink(size_t contact_sheet_poses, bool first_view,
                                            bool keypoints);
std::unique_ptr<OutputSink> makeDepthPng16Sink();
std::unique_ptr<OutputSink> makeSensorPng16Sink();
std::unique_ptr<OutputSink> makeManifestSink();

// The 16-bit PNG depth: millimetres per unit, and a depth's value (0: background, not finite,
// or beyond 65,535 units; at least 1 otherwise).
constexpr double kPng16DepthScaleMm = 1.0;
uint16_t depthUnits(float depth_mm);

} // namespace hs
