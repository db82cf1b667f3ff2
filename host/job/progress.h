// handsynth: progress on the log: a bar with poses, poses/s and ETA on a terminal, a plain line
// every 5 s otherwise, nothing when quiet.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdio>

namespace hs {

class Progress {
public:
  // log: null or quiet for no output; total: poses expected, 0 if unknown.
  Progress(std::FILE* log, size_t total);
  // `done` poses complete; final_line forces a line (the last one).
  void update(size_t done, bool final_line);

private:
  using Clock = std::chrono::steady_clock;
  std::FILE* log_;
  size_t total_;
  bool tty_;
  Clock::time_point start_, last_;
};

} // namespace hs
