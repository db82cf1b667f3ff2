// handsynth: hand profiles (data/profiles/*.json) -> the kernels' flat HsRig + joint limits.
#pragma once

#include "host/model/dofs.h"
#include "host/model/palm.h"
#include "kernels/hand_model.h"

#include <array>
#include <string>

namespace hs {

struct DofLimit {
  float lo, hi; // file units (degrees, mm), inclusive
};

struct HandProfile {
  std::string name;   // "default", "paper", or the file stem
  std::string origin; // file it was read from
  HsRig rig{};
  std::array<float, kNumDofs> rest{};      // rest value per DOF, file units
  std::array<DofLimit, kNumDofs> limits{}; // joint limits, file units
  // What the rig was built from, for shaped hands (host/model/shape.h): the chains' fields of
  // the rig before the palm was built, the palm's parameters, and the section rule.
  HsRig chain_rig{};
  bool palm_sheet = false;
  PalmParams palm{};
  bool paper_sections = false; // MODEL section 4: half sizes a third of the bone length
};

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
