#pragma once
/// @file
/// Progress of a long run on a terminal: step, simulated time, steps/s, time left. Silent when
/// standard error is not a terminal (CI logs, pipes).

#include <chrono>
#include <cstdint>
#include <string>

namespace kneecosim {

class ProgressLine {
 public:
  ProgressLine(std::string label, std::int64_t total_steps, double step_s);
  ~ProgressLine();
  /// Redraws at most every 0.2 s; `window` >= 0 adds the window being iterated and its newest
  /// iteration.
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
