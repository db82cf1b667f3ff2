#include "host/sinks/sinks.h"

#include "host/util/error.h"
#include "host/util/file_util.h"
#include "host/util/names.h"

#include <cstdio>

namespace hs {

const std::vector<std::string>& meshFormatNames() {
  static const std::vector<std::string> names = {"ply", "obj", "npy", "none"};
  return names;
}

MeshFormat parseMeshFormat(const std::string& name) {
  if (const int i = findName(meshFormatNames(), name); i >= 0) return MeshFormat(i);
  throw Error("unknown mesh format '" + name + "' (" + joinNames(meshFormatNames()) + ")");
}

const std::vector<std::string>& mapFormatNames() {
  static const std::vector<std::string> names = {"exr", "png16", "depth-exr"};
  return names;
}

void parseMapFormats(const std::string& list, OutputOptions& o) {
  o.maps = o.depth_png16 = o.depth_exr = false;
  if (list == "none") return;
  const std::string valid = " (a comma list of " + joinNames(mapFormatNames()) + "; or none)";
  bool* const flags[] = {&o.maps, &o.depth_png16, &o.depth_exr}; // in mapFormatNames() order
  static_assert(sizeof flags / sizeof flags[0] == 3);
  size_t start = 0;
  while (true) {
    const size_t comma = list.find(',', start);
    const std::string item = list.substr(start, comma == std::string::npos ? comma : comma - start);
    const int i = findName(mapFormatNames(), item);
    bool* flag = i >= 0 ? flags[i] : nullptr;
    if (!flag) throw Error("unknown map format '" + item + "' in '" + list + "'" + valid);
    if (*flag) throw Error("map format '" + item + "' twice in '" + list + "'" + valid);
    *flag = true;
    if (comma == std::string::npos) return;
    start = comma + 1;
  }
}

std::string poseStem(size_t index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06zu", index);
  return buf;
}

void SinkTotals::addFile(const std::string& path) {
  bytes += fileSizeOrZero(path);
  ++files;
}

std::vector<std::unique_ptr<OutputSink>> makeSinks(const OutputOptions& o) {
  // The order is the order of the manifest's "files" keys.
  std::vector<std::unique_ptr<OutputSink>> sinks;
  if (o.mesh == MeshFormat::kPly) sinks.push_back(makePlySink());
  if (o.mesh == MeshFormat::kObj) sinks.push_back(makeObjSink());
  if (o.mesh == MeshFormat::kNpy) sinks.push_back(makeNpyBatchSink());
  if (o.controlnets) sinks.push_back(makeControlNetSink());
  if (o.geometry_image) sinks.push_back(makeGeometryImageSink(o.exr_codec, o.exr_zip_level));
  if (o.maps) sinks.push_back(makeExrMapsSink(o.exr_codec, o.float_normals, o.exr_zip_level));
  if (o.depth_png16) sinks.push_back(makeDepthPng16Sink());
  if (o.sensor_depth) sinks.push_back(makeSensorPng16Sink());
  if (o.depth_exr) sinks.push_back(makeDepthExrSink(o.exr_codec, o.exr_zip_level));
  if (o.preview || o.preview_keypoints)
    sinks.push_back(makePreviewSink(o.contact_sheet_poses, o.preview, o.preview_keypoints));
  sinks.push_back(makeManifestSink());
  return sinks;
}

} // namespace hs
