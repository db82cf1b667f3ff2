// handsynth: pinhole cameras, the five presets around the default hand, camera files.
#include "host/render/camera.h"

#include "host/util/error.h"
#include "host/util/file_util.h"
#include "host/util/json_read.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <sys/stat.h>

namespace hs {

namespace {

using nlohmann::json;

constexpr int kMaxImageSize = 8192;
constexpr double kRigidTolerance = 1e-4;
constexpr double kMaxPixels = 1e6;     // focal lengths and principal point
constexpr double kMaxDistanceMm = 1e6; // camera_from_hand entries
constexpr size_t kMaxCameraName = 64;  // characters

// Look-at point of every preset: the centre of the axis-aligned bounding box of the default
// profile's rest mesh at T = 8 without its forearm stub (part id 17: the presets frame the hand
// to the wrist, as hand data sets crop; the forearm may leave the image): box x
// -110.558..50.241, y -47.464..17.000, z -175.100..12.000. Test Camera.PresetTargetIsRestBoxCentre
// recomputes it from the library and fails if the profile drifts by more than 1 mm.
constexpr double kTarget[3] = {-30.16, -15.23, -81.55};
// Camera centre to target along the optical axis: far enough that perspective stays mild and the
// nearest point of any +-30 deg pose is still ~290 mm away.
constexpr double kDistanceMm = 450.0;

struct Preset {
  const char* name;
  double rows[9]; // camera x (right), y (down), z (forward) axes in hand space
  // fx = fy = focal_scale * min(width, height). Measured: max over the hand's vertices (the
  // forearm's aside) of max(|x/z|, |y/z|) in camera space, over the 13 gestures of
  // data/gestures.csv x rot_x, rot_y, rot_z in {-30, 0, 30} deg (351 poses) and the 1,000 poses
  // of data/poses.csv at T = 8, is M = 0.3994 (back), 0.3839 (palm), 0.3871 (thumb), 0.3818
  // (little), 0.3754 (tips); focal_scale = 0.38 / M, rounded down, leaves >= 12% of the image on
  // every side for the worst of them.
  // Test Camera.PresetsFrameRotatedGestures checks 10..15% on that set.
  double focal_scale;
};

// Image "up" is toward the fingertips in the back/palm views and toward the back of the hand
// in the side and tips views; each row triple is right-handed (x = y cross z).
constexpr Preset kPresets[] = {
    {"back", {1, 0, 0, 0, 0, 1, 0, -1, 0}, 0.95},     // above the back, looking down -y
    {"palm", {-1, 0, 0, 0, 0, 1, 0, 1, 0}, 0.98},     // below the palm, looking up +y
    {"thumb", {0, 0, 1, 0, -1, 0, 1, 0, 0}, 0.98},    // on the -x side, looking along +x
    {"little", {0, 0, -1, 0, -1, 0, -1, 0, 0}, 0.99}, // on the +x side, looking along -x
    {"tips", {-1, 0, 0, 0, -1, 0, 0, 0, 1}, 1.01},    // beyond the fingertips, looking along +z
};

std::string presetList() {
  std::string out;
  for (const std::string& name : cameraPresetNames()) out += (out.empty() ? "" : ", ") + name;
  return out;
}

void checkImageSize(int width, int height, const std::string& where) {
  if (width < 1 || width > kMaxImageSize || height < 1 || height > kMaxImageSize)
    throw Error(where + ": image size " + std::to_string(width) + "x" + std::to_string(height) +
                " out of range (1.." + std::to_string(kMaxImageSize) + " each)");
}

bool isFile(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

// Names become parts of output file names: keep them to a portable character set.
bool isSafeName(const std::string& name) {
  if (name.empty() || name == "." || name == "..") return false;
  for (char ch : name) {
    const bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') ||
                    (ch >= '0' && ch <= '9') || ch == '_' || ch == '-' || ch == '.';
    if (!ok) return false;
  }
  return true;
}

double numberField(const json& obj, const char* key, const std::string& where) {
  auto it = obj.find(key);
  if (it == obj.end()) throw Error(where + ": missing field \"" + key + "\"");
  if (!it->is_number()) throw Error(where + ": field \"" + key + "\" is not a number");
  const double value = it->get<double>();
  if (!std::isfinite(value)) throw Error(where + ": field \"" + key + "\" is not finite");
  return value;
}

int sizeField(const json& obj, const char* key, int fallback, const std::string& where) {
  auto it = obj.find(key);
  if (it == obj.end()) return fallback;
  if (!it->is_number_integer()) throw Error(where + ": field \"" + key + "\" is not an integer");
  const int64_t value = it->get<int64_t>();
  if (value < 1 || value > kMaxImageSize)
    throw Error(where + ": field \"" + key + "\" = " + std::to_string(value) +
                " out of range (1.." + std::to_string(kMaxImageSize) + ")");
  return int(value);
}

// Throws unless m (row-major 4x4) is a rotation + translation to kRigidTolerance.
void checkRigid(const std::array<double, 16>& m, const std::string& where) {
  const std::string field = where + ": field \"camera_from_hand\"";
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double dot = 0;
      for (int k = 0; k < 3; ++k) dot += m[i * 4 + k] * m[j * 4 + k];
      if (std::fabs(dot - (i == j ? 1.0 : 0.0)) > kRigidTolerance)
        throw Error(field + " is not rigid: rotation rows " + std::to_string(i) + " and " +
                    std::to_string(j) + " have dot product " + std::to_string(dot) +
                    " (orthonormal rows expected, tolerance 1e-4)");
    }
  const double det = m[0] * (m[5] * m[10] - m[6] * m[9]) - m[1] * (m[4] * m[10] - m[6] * m[8]) +
                     m[2] * (m[4] * m[9] - m[5] * m[8]);
  if (std::fabs(det - 1.0) > kRigidTolerance)
    throw Error(field + " is not rigid: rotation determinant " + std::to_string(det) +
                " (+1 expected; a mirror is not a camera)");
  const double last[4] = {0, 0, 0, 1};
  for (int k = 0; k < 4; ++k)
    if (std::fabs(m[12 + k] - last[k]) > kRigidTolerance)
      throw Error(field + " is not rigid: last row must be 0 0 0 1");
}

Camera cameraFromJson(const json& obj, int width, int height, const std::string& where) {
  if (!obj.is_object()) throw Error(where + ": expected a JSON object");
  static const std::set<std::string> kKeys = {"name", "fx",    "fy",     "cx",
                                              "cy",   "width", "height", "camera_from_hand"};
  for (auto it = obj.begin(); it != obj.end(); ++it)
    if (!kKeys.count(it.key()))
      throw Error(where + ": unknown field \"" + it.key() +
                  "\" (fields: name, fx, fy, cx, cy, width, height, camera_from_hand)");
  Camera cam;
  auto name = obj.find("name");
  if (name == obj.end()) throw Error(where + ": missing field \"name\"");
  if (!name->is_string()) throw Error(where + ": field \"name\" is not a string");
  cam.name = name->get<std::string>();
  if (!isSafeName(cam.name))
    throw Error(where + ": field \"name\" = \"" + cam.name +
                "\" must be non-empty letters, digits, '_', '-' or '.'");
  // It becomes part of every map's file name (<index>_<name>_depth.png): keep those short.
  if (cam.name.size() > kMaxCameraName)
    throw Error(where + ": field \"name\" is " + std::to_string(cam.name.size()) +
                " characters long (at most " + std::to_string(kMaxCameraName) + ")");
  cam.fx = numberField(obj, "fx", where);
  cam.fy = numberField(obj, "fy", where);
  cam.cx = numberField(obj, "cx", where);
  cam.cy = numberField(obj, "cy", where);
  // Sane ranges (docs/sampling-and-cameras.md "Cameras"): a float32 projection of any hand stays
  // finite.
  if (!(cam.fx > 0 && cam.fx <= kMaxPixels))
    throw Error(where + ": field \"fx\" must be in (0, 1e6]");
  if (!(cam.fy > 0 && cam.fy <= kMaxPixels))
    throw Error(where + ": field \"fy\" must be in (0, 1e6]");
  if (std::fabs(cam.cx) > kMaxPixels) throw Error(where + ": field \"cx\" must be in [-1e6, 1e6]");
  if (std::fabs(cam.cy) > kMaxPixels) throw Error(where + ": field \"cy\" must be in [-1e6, 1e6]");
  cam.width = sizeField(obj, "width", width, where);
  cam.height = sizeField(obj, "height", height, where);
  checkImageSize(cam.width, cam.height, where);
  auto mat = obj.find("camera_from_hand");
  if (mat == obj.end()) throw Error(where + ": missing field \"camera_from_hand\"");
  if (!mat->is_array() || mat->size() != 16)
    throw Error(where +
                ": field \"camera_from_hand\" must be a list of 16 numbers (row-major 4x4)");
  for (size_t k = 0; k < 16; ++k) {
    const json& v = (*mat)[k];
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      throw Error(where + ": field \"camera_from_hand\" entry " + std::to_string(k) +
                  " is not a finite number");
    cam.camera_from_hand[k] = v.get<double>();
    if (std::fabs(cam.camera_from_hand[k]) > kMaxDistanceMm)
      throw Error(where + ": field \"camera_from_hand\" entry " + std::to_string(k) +
                  " must be in [-1e6, 1e6] (mm)");
  }
  checkRigid(cam.camera_from_hand, where);
  return cam;
}

std::vector<Camera> loadCameraFile(const std::string& path, int width, int height) {
  const std::string text = readFile(path);
  const json doc = parseJsonStrict(text, path);
  std::vector<Camera> cams;
  if (doc.is_array()) {
    if (doc.empty()) throw Error(path + ": empty camera list");
    for (size_t i = 0; i < doc.size(); ++i)
      cams.push_back(cameraFromJson(doc[i], width, height, path + ": camera " + std::to_string(i)));
  } else {
    cams.push_back(cameraFromJson(doc, width, height, path + ": camera 0"));
  }
  std::set<std::string> seen;
  for (size_t i = 0; i < cams.size(); ++i)
    if (!seen.insert(cams[i].name).second)
      throw Error(path + ": camera " + std::to_string(i) + ": field \"name\": duplicate name \"" +
                  cams[i].name + "\"");
  return cams;
}

} // namespace

std::array<double, 3> Camera::toCamera(const double* p_hand) const {
  const std::array<double, 16>& m = camera_from_hand;
  std::array<double, 3> out;
  for (int r = 0; r < 3; ++r)
    out[r] =
        m[r * 4] * p_hand[0] + m[r * 4 + 1] * p_hand[1] + m[r * 4 + 2] * p_hand[2] + m[r * 4 + 3];
  return out;
}

std::array<double, 3> Camera::centreInHand() const {
  const std::array<double, 16>& m = camera_from_hand;
  std::array<double, 3> c;
  for (int k = 0; k < 3; ++k)
    c[size_t(k)] = -(m[size_t(k)] * m[3] + m[size_t(4 + k)] * m[7] + m[size_t(8 + k)] * m[11]);
  return c;
}

std::array<double, 2> Camera::project(const std::array<double, 3>& p_cam) const {
  return {fx * p_cam[0] / p_cam[2] + cx, fy * p_cam[1] / p_cam[2] + cy};
}

const std::vector<std::string>& cameraPresetNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const Preset& p : kPresets) out.push_back(p.name);
    return out;
  }();
  return names;
}

Camera presetCamera(const std::string& name, int width, int height) {
  for (const Preset& p : kPresets) {
    if (name != p.name) continue;
    checkImageSize(width, height, "camera \"" + name + "\"");
    Camera cam;
    cam.name = p.name;
    cam.width = width;
    cam.height = height;
    cam.fx = cam.fy = p.focal_scale * std::min(width, height);
    cam.cx = 0.5 * width;
    cam.cy = 0.5 * height;
    // Camera centre C = target - d * z_axis; t = -R C puts the target at (0, 0, d).
    double centre[3];
    for (int k = 0; k < 3; ++k) centre[k] = kTarget[k] - kDistanceMm * p.rows[6 + k];
    std::array<double, 16>& m = cam.camera_from_hand;
    m = {};
    for (int r = 0; r < 3; ++r) {
      double t = 0;
      for (int k = 0; k < 3; ++k) {
        m[r * 4 + k] = p.rows[r * 3 + k];
        t -= p.rows[r * 3 + k] * centre[k];
      }
      m[r * 4 + 3] = t;
    }
    m[15] = 1;
    return cam;
  }
  throw Error("unknown camera preset \"" + name + "\" (presets: " + presetList() +
              ", or \"all\", or a JSON camera file)");
}

std::vector<Camera> loadCameras(const std::string& spec, int width, int height) {
  if (spec.empty())
    throw Error("empty camera spec (presets: " + presetList() +
                ", \"all\", a comma-separated list, or a JSON camera file)");
  std::vector<Camera> cams;
  if (spec == "all") {
    for (const std::string& name : cameraPresetNames())
      cams.push_back(presetCamera(name, width, height));
    return cams;
  }
  // A list of preset names wins over a file of the same name; anything else that looks like a
  // file is read as one.
  std::vector<std::string> names;
  size_t start = 0;
  while (true) {
    const size_t comma = spec.find(',', start);
    names.push_back(spec.substr(start, comma == std::string::npos ? comma : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  bool all_presets = true;
  for (const std::string& n : names) {
    bool known = false;
    for (const std::string& p : cameraPresetNames()) known = known || n == p;
    all_presets = all_presets && known;
  }
  const bool json_name = spec.size() > 5 && spec.compare(spec.size() - 5, 5, ".json") == 0;
  if (!all_presets && (json_name || isFile(spec))) return loadCameraFile(spec, width, height);
  std::set<std::string> seen;
  for (const std::string& n : names) {
    if (!seen.insert(n).second)
      throw Error("camera spec \"" + spec + "\": preset \"" + n + "\" given twice");
    cams.push_back(presetCamera(n, width, height)); // throws for unknown names, listing presets
  }
  return cams;
}

std::array<int, 2> parseImageSize(const std::string& text) {
  const std::string error = "invalid image size \"" + text + "\": expected WxH (e.g. 256x256), " +
                            "each 1.." + std::to_string(kMaxImageSize);
  const size_t x = text.find_first_of("xX");
  if (x == std::string::npos || x == 0 || x + 1 >= text.size()) throw Error(error);
  std::array<int, 2> out{};
  const std::string parts[2] = {text.substr(0, x), text.substr(x + 1)};
  for (int k = 0; k < 2; ++k) {
    if (parts[k].size() > 5) throw Error(error);
    int value = 0;
    for (char ch : parts[k]) {
      if (ch < '0' || ch > '9') throw Error(error);
      value = value * 10 + (ch - '0');
    }
    if (value < 1 || value > kMaxImageSize) throw Error(error);
    out[k] = value;
  }
  return out;
}

Camera mirroredCamera(const Camera& c) {
  Camera m = c;
  for (int i = 0; i < 3; ++i) {
    m.camera_from_hand[size_t(i * 4)] = -m.camera_from_hand[size_t(i * 4)]; // column 0: Mh
    m.camera_from_hand[size_t(i)] = -m.camera_from_hand[size_t(i)];         // row 0: Mc
  }
  m.camera_from_hand[3] = -m.camera_from_hand[3]; // the translation's x (row 0 of Mc)
  m.cx = double(c.width) - c.cx;
  return m;
}

} // namespace hs
