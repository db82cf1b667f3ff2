// handsynth: lists of accepted names: a name's position, and the list as text for messages and
// help ("a, b, c"). Each parser finds and lists the names of its own names() function, so its
// message cannot disagree with it.
#pragma once

#include <string>
#include <vector>

namespace hs {

// The position of `name` in `names` (a parser's enum value, for names in enum order), or -1.
inline int findName(const std::vector<std::string>& names, const std::string& name) {
  for (size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return int(i);
  return -1;
}

inline std::string joinNames(const std::vector<std::string>& names,
                             const std::string& separator = ", ") {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) out += (i ? separator : std::string()) + names[i];
  return out;
}

} // namespace hs
