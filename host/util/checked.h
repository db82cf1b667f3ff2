// handsynth: small checked conversions shared by the file readers.
#pragma once

#include <charconv>
#include <cstddef>
#include <limits>
#include <string_view>
#include <system_error>

namespace hs {

// Parses a whole string_view as an unsigned decimal; false on anything else.
inline bool parseSize(std::string_view text, size_t& value) {
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  return ec == std::errc() && ptr == end;
}

// a * b without wrapping; false on overflow.
inline bool mulSize(size_t a, size_t b, size_t& out) {
  if (a != 0 && b > std::numeric_limits<size_t>::max() / a) return false;
  out = a * b;
  return true;
}

} // namespace hs
