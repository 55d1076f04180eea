// A progress bar on stderr for runs that take longer than a second. On a terminal it
// redraws one line; otherwise (a log, CI) it prints a line every 10 %. Silent for
// quick runs, and when disabled.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace ossicle::runtime {

class Progress {
 public:
  Progress(std::string what, bool enabled = true);
  ~Progress();
  // fraction in [0, 1]; cheap enough to call from an observer at every output sample
  void update(double fraction);
  // a run of `total` countable items (sweep points), `done` of them finished, of which
  // `before` were finished before this run started (a resumed sweep): shows done/total,
  // the rate of this run and the time left at that rate
  void update(size_t done, size_t total, size_t before);
  void finish();

 private:
  std::string what_;
  bool enabled_, tty_, shown_ = false, finished_ = false;
  int last_decile_ = -1, last_width_ = -1;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace ossicle::runtime
