#pragma once
/// @file
/// Progress of a long run: step, simulated time, steps/s, time left, on standard error. On a
/// terminal one line redrawn every 0.2 s; otherwise (a pipe, `| tee`, a CI log) a plain line every
/// kPlainLinePeriod.

#include <chrono>
#include <cstdint>
#include <string>

namespace kneecosim {

/// How often a progress line is printed when standard error is not a terminal.
inline constexpr std::chrono::seconds kPlainLinePeriod{5};

class ProgressLine {
 public:
  ProgressLine(std::string label, std::int64_t total_steps, double step_s);
  ~ProgressLine();
  /// Redraws at most every 0.2 s (a terminal), prints at most every kPlainLinePeriod (else);
  /// `window` >= 0 adds the window being iterated and its newest iteration.
  void Update(std::int64_t steps_done, std::int64_t window = -1, int iteration = 0);
  /// Clears the line.
  void Finish();

 private:
  std::string label_;
  std::int64_t total_steps_;
  double step_s_;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace kneecosim
