#include "host/io/controlnet_json.h"

#include "host/model/layout.h"
#include "host/util/json_text.h"

namespace hs {

namespace {

void appendVec3(std::string& out, HsVec3 v) {
  const float f[3] = {v.x, v.y, v.z};
  appendFloats(out, f, 3);
}

} // namespace

std::string controlNetJson(const Topology& topo, const HsRig& rig, const float* dofs_kernel,
                           const float* ctrl) {
  HsSkeleton sk;
  hs_skeleton(&rig, dofs_kernel, &sk);
  std::string out;
  out.reserve(64 * 1024);
  out += "{\"joints\":[";
  for (int j = 0; j < HS_NUM_JOINTS; ++j) {
    if (j) out += ',';
    appendVec3(out, sk.joint[j]);
  }
  out += "],\"patches\":[";
  for (size_t p = 0; p < topo.patches.size(); ++p) {
    const PatchInfo& info = topo.patches[p];
    const HsBone& bone = sk.bone[info.bone_index];
    if (p) out += ',';
    out += "\n{\"bone\":";
    appendJsonString(out, info.bone);
    out += ",\"side\":\"";
    out += info.side;
    out += "\",\"from\":" + std::to_string(info.from) + ",\"to\":" + std::to_string(info.to);
    out += ",\"frame\":{\"d\":";
    appendVec3(out, bone.d);
    out += ",\"e\":";
    appendVec3(out, bone.e);
    out += ",\"n\":";
    appendVec3(out, bone.n);
    out += "},\"points\":[";
    for (int i = 0; i < 4; ++i) {
      if (i) out += ',';
      out += '[';
      for (int j = 0; j < 4; ++j) {
        if (j) out += ',';
        appendFloats(out,
                     ctrl + size_t(info.slot) * kCtrlFloatsPerPatch + size_t(hs_point_floats(i, j)),
                     HS_FLOATS_PER_CTRL_POINT);
      }
      out += ']';
    }
    out += "]}";
  }
  out += "\n]}\n";
  return out;
}

} // namespace hs
