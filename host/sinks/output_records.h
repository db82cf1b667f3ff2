// handsynth: the outputs of a run as its records state them: the run record's "outputs"
// object (what decides the files' bytes, so that --resume can compare and merge can make the
// same sinks again) and dataset.json's annotation contract (docs/conventions.md). Kept with
// the sinks, which own the formats: the job layer names none.
#pragma once

#include "host/model/hand_side.h"
#include "host/sinks/sinks.h"

#include <nlohmann/json.hpp>

#include <string>

namespace hs {

// The run record's "outputs" object of `outputs`. Outputs added later are recorded only when
// on, so earlier runs' records stay comparable.
nlohmann::json outputOptionsJson(const OutputOptions& outputs);

// The outputs a run record names (its "outputs", as outputOptionsJson writes them), so that a
// merge makes the same sinks as the run. Throws hs::Error naming `path` when they are not
// there or not of this program's kinds.
OutputOptions outputOptionsOfRecord(const nlohmann::json& record, const std::string& path);

// The annotation contract (docs: conventions), stated in every run's dataset.json:
// "\"conventions\":{...}".
std::string conventionsJson(const OutputOptions& outputs, HandSide hand,
                            const std::string& joint_order);

} // namespace hs
