// handsynth: reading JSON input files strictly: a duplicate key, a number that does
// not fit a double (1e999) or any syntax error is bad input naming the file, never an internal
// error.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

namespace hs {

// Parses `text`; throws hs::Error "<origin>: ..." on invalid JSON (with nlohmann's position),
// on a number out of range, and on a key given twice in one object (naming it).
nlohmann::json parseJsonStrict(const std::string& text, const std::string& origin);

} // namespace hs
