// handsynth: the one exception type for bad user input and failed I/O.
#pragma once

#include <stdexcept>
#include <string>

namespace hs {

// Bad input from a user (malformed file, out-of-range value, unknown name) or a failed write.
// The message names the file and, where it applies, the row and column; the CLI prints it and
// exits non-zero. Programmer errors are asserts, not Errors.
class Error : public std::runtime_error {
public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// A finite value outside its range (a joint limit, the shape range) read while clamping was
// off: the bad input that clamping would have accepted. Front ends tell it apart by this type,
// never by the message, to name their own way of turning clamping on (the CLI: --clamp).
class OutOfRangeError : public Error {
public:
  using Error::Error;
};

} // namespace hs
