// handsynth: hand profiles (data/profiles/*.json) -> the kernels' flat HsRig + joint limits.
#pragma once

#include "host/model/dofs.h"
#include "host/model/palm.h"
#include "kernels/hand_model.h"

#include <array>
#include <string>
#include <utility>
#include <vector>

namespace hs {

struct DofLimit {
  float lo, hi; // file units (degrees, mm), inclusive
};

// A coupled limit: the upper limit of DOF `dof` as a function of DOF `by` (file units), linear
// between the points (by ascending), constant beyond the first and the last; the DOF's own
// upper limit still applies. Profile key "coupled_limits" (docs/hand-model.md "Hand profiles");
// the default profile bounds each finger's DIP by its PIP where the finger would fold into
// itself.
struct CoupledLimit {
  int dof = -1, by = -1;
  std::vector<std::pair<float, float>> points; // (by value, upper limit of dof), by ascending
  // The upper limit of `dof` at by = x (before the DOF's own limits).
  float upperAt(float x) const;
};

struct HandProfile {
  std::string name;   // "default", "paper", or the file stem
  std::string origin; // file it was read from
  HsRig rig{};
  std::array<float, kNumDofs> rest{};      // rest value per DOF, file units
  std::array<DofLimit, kNumDofs> limits{}; // joint limits, file units
  // At most one per DOF; a `by` DOF is never itself coupled, so one pass settles a pose.
  std::vector<CoupledLimit> coupled;
  // What the rig was built from, for shaped hands (host/model/shape.h): the chains' fields of
  // the rig before the palm was built, the palm's parameters, and the section rule.
  HsRig chain_rig{};
  bool palm_sheet = false;
  PalmParams palm{};
  bool paper_sections = false; // MODEL section 4: half sizes a third of the bone length
};

// The limits of DOF `dof` in `pose` (kNumDofs values, file units): profile.limits[dof] with
// the upper end lowered by the DOF's coupled limit at the pose's `by` value (never below lo).
DofLimit limitInPose(const HandProfile& profile, int dof, const float* pose);
// The coupled limit on `dof`, or null.
const CoupledLimit* coupledLimitOf(const HandProfile& profile, int dof);

// Chain names in HsRig order: thumb, index, middle, ring, little.
const std::array<const char*, HS_NUM_CHAINS>& chainNames();

// Directory holding the bundled profiles: dataDir() + "/profiles" (host/util/data_dir.h).
std::string profileDir();

// Load a profile by bundled name ("default", "paper") or by path to a .json file.
// Throws hs::Error naming the file and the offending key on malformed or out-of-range data.
HandProfile loadProfile(const std::string& name_or_path);

// Parse a profile from JSON text; `origin` names the source in error messages.
HandProfile parseProfile(const std::string& json_text, const std::string& origin);

} // namespace hs
