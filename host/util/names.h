// handsynth: a list of accepted names as text, for messages and help ("a, b, c"): each parser
// lists the names of its own names() function, so its message cannot disagree with it.
#pragma once

#include <string>
#include <vector>

namespace hs {

inline std::string joinNames(const std::vector<std::string>& names,
                             const std::string& separator = ", ") {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) out += (i ? separator : std::string()) + names[i];
  return out;
}

} // namespace hs
