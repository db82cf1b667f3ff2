#include "host/sinks/output_records.h"

#include "host/io/exr_io.h"
#include "host/model/topology.h"
#include "host/render/keypoints.h"
#include "host/util/error.h"

namespace hs {

nlohmann::json outputOptionsJson(const OutputOptions& o) {
  nlohmann::json r = {{"mesh", int(o.mesh)},
                      {"maps", o.maps},
                      {"depth_png16", o.depth_png16},
                      {"exr_codec", exrCodecName(o.exr_codec)},
                      {"exr_zip_level", o.exr_zip_level},
                      {"float_normals", o.float_normals},
                      {"geometry_image", o.geometry_image},
                      {"preview", o.preview},
                      {"contact_sheet_poses", o.contact_sheet_poses},
                      {"controlnets", o.controlnets}};
  if (o.depth_exr) r["depth_exr"] = true;
  if (o.preview_keypoints) r["preview_keypoints"] = true;
  if (o.sensor_depth) r["sensor_depth"] = true;
  return r;
}

OutputOptions outputOptionsOfRecord(const nlohmann::json& record, const std::string& path) {
  const auto it = record.find("outputs");
  if (it == record.end() || !it->is_object()) throw Error(path + ": no \"outputs\" object");
  const nlohmann::json& o = *it;
  auto flag = [&](const char* key, bool absent) {
    const auto v = o.find(key);
    if (v == o.end()) return absent; // outputs added later are recorded only when on
    if (!v->is_boolean()) throw Error(path + ": outputs." + key + ": not true or false");
    return v->get<bool>();
  };
  auto number = [&](const char* key) {
    const auto v = o.find(key);
    if (v == o.end() || !v->is_number_unsigned())
      throw Error(path + ": outputs." + key + ": not a non-negative integer");
    return v->get<size_t>();
  };
  OutputOptions out;
  const size_t mesh = number("mesh");
  if (mesh > size_t(MeshFormat::kNone)) throw Error(path + ": outputs.mesh: unknown format");
  out.mesh = MeshFormat(mesh);
  out.maps = flag("maps", false);
  out.depth_png16 = flag("depth_png16", false);
  out.depth_exr = flag("depth_exr", false);
  out.sensor_depth = flag("sensor_depth", false);
  const auto codec = o.find("exr_codec");
  if (codec == o.end() || !codec->is_string()) throw Error(path + ": outputs.exr_codec: missing");
  out.exr_codec = parseExrCodec(codec->get<std::string>());
  out.exr_zip_level = int(number("exr_zip_level"));
  out.float_normals = flag("float_normals", false);
  out.geometry_image = flag("geometry_image", false);
  out.preview = flag("preview", false);
  out.preview_keypoints = flag("preview_keypoints", false);
  out.contact_sheet_poses = number("contact_sheet_poses");
  out.controlnets = flag("controlnets", false);
  return out;
}

std::string conventionsJson(const OutputOptions& outputs, HandSide hand,
                            const std::string& joint_order) {
  nlohmann::ordered_json c;
  c["units"] = "millimetres; angles in degrees (dofs)";
  c["hand"] = hand == HandSide::kRight  ? "right"
              : hand == HandSide::kLeft ? "left: the right hand mirrored in x (hand space), "
                                          "triangles wound the other way, cameras mirrored"
                                        : "both: per pose (the record's side); a left hand is "
                                          "the right hand mirrored in x, triangles wound the "
                                          "other way, cameras mirrored";
  c["hand_frame"] = "wrist point 0 at the origin, fingers toward -z, the back of the hand "
                    "toward +y, the thumb on the -x side";
  c["camera"] = "OpenCV: x right, y down, z forward along the optical axis; pixel (i, j) "
                "covers [i, i+1) x [j, j+1), (0, 0) the top-left corner; u = fx x / z + cx";
  c["camera_from_hand"] = "row-major 4x4 rigid transform taking hand-space points (mm) to "
                          "camera space: p_camera = camera_from_hand * p_hand";
  c["depth"] = "z-depth along the optical axis in mm (not the distance to the camera centre)";
  c["depth_background"] = "EXR Z: +infinity; 16-bit PNG: 0";
  if (outputs.depth_exr)
    c["depth_exr"] = "maps/<index>_<camera>_depth.exr (the view's depth_exr): one FLOAT channel "
                     "Y equal to the map file's Z (mm, +infinity background), for image "
                     "readers that take only R, G, B, A or Y (OpenCV)";
  // An integer: written as 1 (0 without PNG depth), as the shortest text of the double always
  // was (nlohmann would write a double 1 as 1.0).
  static_assert(kPng16DepthScaleMm == double(int(kPng16DepthScaleMm)),
                "depth_png16_scale_mm is written as an integer");
  c["depth_png16_scale_mm"] = outputs.depth_png16 ? int(kPng16DepthScaleMm) : 0;
  if (outputs.sensor_depth)
    c["depth_sensor"] = "a depth sensor's measurement of the view (dataset.json \"sensor\": its "
                        "model and seed): maps/<index>_<camera>_sensor.png (the view's "
                        "depth_sensor_png16; 16-bit, mm, 0 = invalid) and the EXR map's channel "
                        "Z.sensor (FLOAT, mm, 0 = invalid); the clean depth stays in Z";
  c["normals"] = "unit, camera space (EXR N.X N.Y N.Z); background 0, 0, 0";
  c["joint_order"] = joint_order;
  nlohmann::ordered_json& joints = c["joints"] = nlohmann::ordered_json::array();
  for (size_t j = 0; j < keypointNames().size(); ++j)
    joints.push_back(keypointNames()[size_t(jointOrder(joint_order)[j])]);
  c["keypoints"] = "joint centres; the five tips on the skin (the tip caps' apexes); 2-D "
                   "keypoints in pixels, visible = not occluded in the view's depth map";
  c["part_ids"] = partNames();
  return "\"conventions\":" + c.dump();
}

} // namespace hs
