#include "host/job/progress.h"

#include <algorithm>
#include <string>
#include <unistd.h>

namespace hs {

Progress::Progress(std::FILE* log, size_t total)
    : log_(log), total_(total), tty_(log_ && isatty(fileno(log_))), start_(Clock::now()),
      last_(start_) {}

void Progress::update(size_t done, bool final_line) {
  if (!log_) return;
  const double t = std::chrono::duration<double>(Clock::now() - start_).count();
  const double since = std::chrono::duration<double>(Clock::now() - last_).count();
  if (!final_line && since < (tty_ ? 0.2 : 5.0)) return;
  last_ = Clock::now();
  const double rate = t > 0 ? double(done) / t : 0.0;
  if (tty_) {
    const int width = 30;
    int filled = total_ ? int(double(width) * double(done) / double(total_)) : 0;
    filled = std::min(filled, width);
    std::string bar(size_t(filled), '#');
    bar.append(size_t(width - filled), '.');
    const double eta = rate > 0 && total_ > done ? double(total_ - done) / rate : 0.0;
    std::fprintf(log_, "\r[%s] %zu/%zu poses  %.0f poses/s  ETA %.0fs ", bar.c_str(), done, total_,
                 rate, eta);
    if (final_line) std::fputc('\n', log_);
  } else {
    std::fprintf(log_, "handsynth: %zu/%zu poses, %.0f poses/s\n", done, total_, rate);
  }
  std::fflush(log_);
}

} // namespace hs
