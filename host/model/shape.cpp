#include "host/model/shape.h"

#include "host/model/palm.h"
#include "host/model/profile.h"
#include "host/util/random.h"

#include <algorithm>
#include <cmath>

namespace hs {

const std::array<ShapeInfo, kShapeDims>& shapeTable() {
  // Spreads (docs/hand-model.md "Hand shapes"): hand length varies by about 6% (standard deviation
  // over mean) across adult men and women together (ANSUR II hand length: men 194.6 +- 9.4 mm,
  // women 180.8 +- 8.8 mm); a finger's length relative to the hand by about 2.5% (the 2D:4D digit
  // ratio, one finger over another, has a standard deviation of about 0.03); a finger's breadth
  // relative to the hand by about 4%, and the palm's breadth relative to its length by about 4%
  // (ANSUR II hand breadth 88.3 +- 4.2 mm in men, which mostly follows hand length).
  static const std::array<ShapeInfo, kShapeDims> table = {{
      {"shape_scale", 0.06},
      {"shape_length_thumb", 0.025},
      {"shape_length_index", 0.025},
      {"shape_length_middle", 0.025},
      {"shape_length_ring", 0.025},
      {"shape_length_little", 0.025},
      {"shape_breadth_thumb", 0.04},
      {"shape_breadth_index", 0.04},
      {"shape_breadth_middle", 0.04},
      {"shape_breadth_ring", 0.04},
      {"shape_breadth_little", 0.04},
      {"shape_palm_breadth", 0.04},
  }};
  return table;
}

int findShape(std::string_view name) {
  const auto& table = shapeTable();
  for (int i = 0; i < kShapeDims; ++i)
    if (name == table[size_t(i)].name) return i;
  return -1;
}

std::array<float, kShapeDims> meanShape() {
  std::array<float, kShapeDims> s;
  s.fill(1.0f);
  return s;
}

bool isMeanShape(const float* shape) {
  for (int i = 0; i < kShapeDims; ++i)
    if (shape[i] != 1.0f) return false;
  return true;
}

namespace {

float times(float v, double f) {
  return float(double(v) * f);
}

PalmSection scaled(PalmSection s, double scale, double breadth) {
  s.centre_y *= scale;
  s.z *= scale;
  s.half_breadth *= scale * breadth;
  s.dorsal *= scale;
  s.palmar *= scale;
  return s;
}

// Inverse of the standard normal CDF (Acklam's rational approximation, relative error below
// 1.2e-9, then one Halley step on erfc: as good as double allows).
double normalQuantile(double p) {
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  const double lo = 0.02425;
  double x;
  if (p < lo) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p <= 1 - lo) {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  } else {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = e * std::sqrt(2 * M_PI) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

} // namespace

HsRig shapedRig(const HandProfile& profile, const float* shape) {
  if (isMeanShape(shape)) return profile.rig;
  const double s = shape[kShapeScale], palm = shape[kShapePalmBreadth];
  HsRig rig = profile.chain_rig;
  for (int c = 0; c < HS_NUM_CHAINS; ++c) {
    const double length = s * shape[kShapeLength + c], breadth = s * shape[kShapeBreadth + c];
    for (int x = 0; x < 3; ++x) {
      const double across = x == 0 ? palm : 1.0; // the palm breadth acts along x only
      rig.base[c][x] = times(rig.base[c][x], s * across);
      rig.root[c][x] = times(rig.root[c][x], s * across);
    }
    for (int b = 0; b < 3; ++b) rig.length[c][b] = times(rig.length[c][b], length);
    // The fixed bone's sections too: a finger's knuckle ring is the mean of its fixed and first
    // movable bones' (hs_join_ball), so the whole finger is as broad as its factor says.
    rig.half_width[c][0] = times(rig.half_width[c][0], breadth * palm);
    rig.half_height[c][0] = times(rig.half_height[c][0], breadth);
    for (int b = 1; b < HS_BONES_PER_CHAIN; ++b) {
      if (profile.paper_sections) {
        // MODEL section 4 from the shaped lengths, then the breadth factor.
        rig.half_width[c][b] = rig.half_height[c][b] =
            float(double(rig.length[c][b - 1]) / 3.0 * shape[kShapeBreadth + c]);
      } else {
        rig.half_width[c][b] = times(rig.half_width[c][b], breadth);
        rig.half_height[c][b] = times(rig.half_height[c][b], breadth);
      }
    }
    if (profile.paper_sections) {
      // Bone 0's half size is a third of base -> root (MODEL section 4), scaled with them.
      double len = 0;
      for (int x = 0; x < 3; ++x)
        len += std::pow(double(rig.root[c][x]) - double(rig.base[c][x]), 2);
      rig.half_width[c][0] = rig.half_height[c][0] = float(std::sqrt(len) / 3.0);
    }
    rig.tip_cap[c] = times(rig.tip_cap[c], length);
    rig.tip_pad[c] = times(rig.tip_pad[c], breadth);
    rig.wrist_cap[c] = times(rig.wrist_cap[c], s);
  }
  if (profile.palm_sheet) {
    PalmParams pp = profile.palm;
    pp.wrist = scaled(pp.wrist, s, palm);
    pp.mid = scaled(pp.mid, s, palm);
    pp.web_drop *= s;
    pp.margin_radial *= s;
    pp.margin_ulnar *= s;
    pp.hypothenar *= s;
    pp.collar_handle *= s;
    pp.forearm_length *= s;
    pp.end_dome *= s;
    buildPalmSheet(rig, pp);
  }
  return rig;
}

void sampleShape(float* shape, uint64_t seed, uint64_t index, uint64_t stream_base) {
  constexpr double kTruncate = 2.5;
  const double p_lo = 0.5 * std::erfc(kTruncate / std::sqrt(2.0)), p_hi = 1.0 - p_lo;
  for (int i = 0; i < kShapeDims; ++i) {
    const double u = uniform01(seed, index, stream_base + uint64_t(i));
    const double z = std::clamp(normalQuantile(p_lo + (p_hi - p_lo) * u), -kTruncate, kTruncate);
    shape[i] = float(1.0 + shapeTable()[size_t(i)].sd * z);
  }
}

} // namespace hs
