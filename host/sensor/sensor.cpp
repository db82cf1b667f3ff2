// Sensor models: reading them (built-in files and users' files, strictly) and their JSON.
#include "host/sensor/sensor.h"

#include "host/util/data_dir.h"
#include "host/util/error.h"
#include "host/util/file_util.h"
#include "host/util/json_read.h"
#include "host/util/json_text.h"
#include "host/util/names.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

namespace hs {

using nlohmann::json;

namespace {

std::string sensorDir() {
  return dataDir() + "/sensors";
}

// Reads one stage object: every key of `keys` required, no other; each number checked against
// its range [lo, hi].
class StageReader {
public:
  StageReader(const std::string& origin, const json& doc, const char* stage)
      : origin_(origin), stage_(stage) {
    auto it = doc.find(stage);
    if (it == doc.end()) return;
    if (!it->is_object()) fail(stage_, "expected an object");
    obj_ = &*it;
  }
  bool present() const { return obj_ != nullptr; }
  // Fails on keys not in `known`.
  void only(const std::set<std::string>& known) const {
    std::string list;
    for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
    for (auto it = obj_->begin(); it != obj_->end(); ++it)
      if (!known.count(it.key())) fail(stage_ + "." + it.key(), "unknown key (" + list + ")");
  }
  double number(const char* key, double lo, double hi, bool open_lo = false) const {
    const std::string path = stage_ + "." + key;
    auto it = obj_->find(key);
    if (it == obj_->end()) fail(path, "missing");
    if (!it->is_number()) fail(path, "expected a number");
    const double x = it->get<double>();
    if (!std::isfinite(x)) fail(path, "not finite");
    if ((open_lo ? !(x > lo) : !(x >= lo)) || !(x <= hi))
      fail(path,
           std::string("must be in ") + (open_lo ? "(" : "[") + num(lo) + ", " + num(hi) + "]");
    return x;
  }
  int integer(const char* key, int lo, int hi) const {
    const double x = number(key, lo, hi);
    if (x != std::floor(x)) fail(stage_ + "." + key, "expected an integer");
    return int(x);
  }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw Error(origin_ + ": " + key + ": " + what);
  }

private:
  static std::string num(double x) {
    std::string s;
    appendDouble(s, x);
    return s;
  }
  std::string origin_, stage_;
  const json* obj_ = nullptr;
};

} // namespace

bool SensorModel::ideal() const {
  return min_mm == 0 && max_mm == 0 && lateral_px == 0 && lateral_angle_px == 0 && axial_mm == 0 &&
         axial_quad_mm == 0 && axial_linear_mm_per_m == 0 && axial_angle_mm == 0 &&
         baseline_mm == 0 && fattening_px == 0 && shadow_baseline_mm == 0 && flying_mm == 0;
}

std::string SensorModel::json() const {
  nlohmann::ordered_json j;
  j["name"] = name;
  j["range_mm"] = {min_mm, max_mm};
  if (native_width_px) j["native_width_px"] = native_width_px;
  if (lateral_px || lateral_angle_px)
    j["lateral"] = {{"sigma_px", lateral_px}, {"angle_px", lateral_angle_px}};
  if (axial_mm || axial_quad_mm || axial_linear_mm_per_m || axial_angle_mm)
    j["axial"] = {{"base_mm", axial_mm},
                  {"quadratic_mm", axial_quad_mm},
                  {"quadratic_centre_m", axial_quad_m},
                  {"linear_mm_per_m", axial_linear_mm_per_m},
                  {"knee_mm", axial_knee_mm},
                  {"angle_mm", axial_angle_mm}};
  if (baseline_mm)
    j["disparity"] = {{"baseline_mm", baseline_mm},
                      {"step_px", disparity_step_px},
                      {"noise_px", disparity_noise_px}};
  if (window_px)
    j["window"] = {{"size_px", window_px},
                   {"dot_density", dot_density},
                   {"valid_fraction", window_valid},
                   {"inlier_px", window_inlier_px}};
  if (fattening_px) j["fattening"] = {{"px", fattening_px}, {"min_step_mm", fattening_mm}};
  if (shadow_baseline_mm) j["shadow"] = {{"baseline_mm", shadow_baseline_mm}};
  if (flying_mm) j["flying_pixels"] = {{"threshold_mm", flying_mm}};
  return j.dump();
}

SensorModel parseSensorJson(const std::string& text, const std::string& origin) {
  const json doc = parseJsonStrict(text, origin);
  auto fail = [&](const std::string& key, const std::string& what) {
    throw Error(origin + ": " + key + ": " + what);
  };
  if (!doc.is_object()) fail("(top level)", "expected an object");
  static const std::set<std::string> kTop = {
      "name",  "description", "sources", "range_mm",  "native_width_px", "lateral",
      "axial", "disparity",   "window",  "fattening", "shadow",          "flying_pixels"};
  for (auto it = doc.begin(); it != doc.end(); ++it)
    if (!kTop.count(it.key())) fail(it.key(), "unknown key");
  SensorModel m;
  auto name = doc.find("name");
  if (name == doc.end()) fail("name", "missing");
  if (!name->is_string() || name->get<std::string>().empty())
    fail("name", "expected a non-empty string");
  m.name = name->get<std::string>();
  if (auto d = doc.find("description"); d != doc.end()) {
    if (!d->is_string()) fail("description", "expected a string");
    m.description = d->get<std::string>();
  }
  if (auto s = doc.find("sources"); s != doc.end()) {
    if (!s->is_array()) fail("sources", "expected an array of strings");
    for (const json& e : *s)
      if (!e.is_string()) fail("sources", "expected an array of strings");
  }
  auto range = doc.find("range_mm");
  if (range == doc.end()) fail("range_mm", "missing");
  if (!range->is_array() || range->size() != 2 || !(*range)[0].is_number() ||
      !(*range)[1].is_number())
    fail("range_mm", "expected [min, max] in mm");
  m.min_mm = (*range)[0].get<double>();
  m.max_mm = (*range)[1].get<double>();
  if (!std::isfinite(m.min_mm) || !std::isfinite(m.max_mm) || m.min_mm < 0 || m.max_mm > 100000 ||
      (m.max_mm != 0 && m.max_mm <= m.min_mm))
    fail("range_mm", "expected 0 <= min < max <= 100000 (max 0: no upper limit)");

  if (auto nw = doc.find("native_width_px"); nw != doc.end()) {
    if (!nw->is_number() || !std::isfinite(nw->get<double>()) || nw->get<double>() < 16 ||
        nw->get<double>() > 16384 || nw->get<double>() != std::floor(nw->get<double>()))
      fail("native_width_px", "expected an integer in [16, 16384]");
    m.native_width_px = nw->get<double>();
  }
  if (StageReader r(origin, doc, "lateral"); r.present()) {
    r.only({"sigma_px", "angle_px"});
    m.lateral_px = r.number("sigma_px", 0, 10);
    m.lateral_angle_px = r.number("angle_px", 0, 10);
  }
  if (StageReader r(origin, doc, "axial"); r.present()) {
    r.only({"base_mm", "quadratic_mm", "quadratic_centre_m", "linear_mm_per_m", "knee_mm",
            "angle_mm"});
    m.axial_mm = r.number("base_mm", 0, 1000);
    m.axial_quad_mm = r.number("quadratic_mm", 0, 1000);
    m.axial_quad_m = r.number("quadratic_centre_m", 0, 100);
    m.axial_linear_mm_per_m = r.number("linear_mm_per_m", 0, 1000);
    m.axial_knee_mm = r.number("knee_mm", 0, 100000);
    m.axial_angle_mm = r.number("angle_mm", 0, 1000);
  }
  if (StageReader r(origin, doc, "disparity"); r.present()) {
    r.only({"baseline_mm", "step_px", "noise_px"});
    m.baseline_mm = r.number("baseline_mm", 0, 1000, true);
    m.disparity_step_px = r.number("step_px", 0, 1);
    m.disparity_noise_px = r.number("noise_px", 0, 10);
  }
  if (StageReader r(origin, doc, "window"); r.present()) {
    r.only({"size_px", "dot_density", "valid_fraction", "inlier_px"});
    if (m.baseline_mm == 0) r.fail("window", "needs the disparity stage");
    m.window_px = r.integer("size_px", 3, 31);
    if (m.window_px % 2 == 0) r.fail("window.size_px", "must be odd");
    m.dot_density = r.number("dot_density", 0, 1, true);
    m.window_valid = r.number("valid_fraction", 0, 1, true);
    m.window_inlier_px = r.number("inlier_px", 0, 100, true);
    if (m.disparity_step_px == 0) r.fail("window", "needs disparity.step_px > 0");
  }
  if (StageReader r(origin, doc, "fattening"); r.present()) {
    r.only({"px", "min_step_mm"});
    m.fattening_px = r.integer("px", 1, 32);
    m.fattening_mm = r.number("min_step_mm", 0, 100000, true);
  }
  if (StageReader r(origin, doc, "shadow"); r.present()) {
    r.only({"baseline_mm"});
    m.shadow_baseline_mm = r.number("baseline_mm", -1000, 1000);
    if (m.shadow_baseline_mm == 0) r.fail("shadow.baseline_mm", "must not be 0");
  }
  if (StageReader r(origin, doc, "flying_pixels"); r.present()) {
    r.only({"threshold_mm"});
    m.flying_mm = r.number("threshold_mm", 0, 100000, true);
  }
  return m;
}

std::vector<std::string> sensorNames() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(sensorDir(), ec)) {
    const std::string f = e.path().filename().string();
    if (f.size() > 5 && f.compare(f.size() - 5, 5, ".json") == 0)
      names.push_back(f.substr(0, f.size() - 5));
  }
  std::sort(names.begin(), names.end());
  return names;
}

SensorModel loadSensor(const std::string& spec) {
  if (spec == "ideal") return SensorModel(); // needs no file (data/sensors/ideal.json says so)
  const bool file = spec.find('/') != std::string::npos ||
                    (spec.size() > 5 && spec.compare(spec.size() - 5, 5, ".json") == 0);
  const std::string path = file ? spec : sensorDir() + "/" + spec + ".json";
  std::error_code ec;
  if (!file && !std::filesystem::is_regular_file(path, ec))
    throw Error("unknown sensor '" + spec + "' (" + joinNames(sensorNames()) +
                ", or a sensor .json file)");
  return parseSensorJson(readFile(path), path);
}

} // namespace hs
