#include "orchestrator/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

namespace kneecosim {

ProgressLine::ProgressLine(std::string label, std::int64_t total_steps, double step_s)
    : label_(std::move(label)),
      total_steps_(total_steps),
      step_s_(step_s),
      enabled_(isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

ProgressLine::~ProgressLine() { Finish(); }

void ProgressLine::Update(std::int64_t steps_done, std::int64_t window, int iteration) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_draw_ < std::chrono::milliseconds(200) && steps_done < total_steps_) return;
  last_draw_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? steps_done / elapsed : 0.0;
  const double left = rate > 0 ? (total_steps_ - steps_done) / rate : 0.0;
  const std::string where =
      window >= 0 ? fmt::format("  window {} iteration {}", window, iteration) : std::string();
  fmt::print(stderr, "\r\033[K{}: step {}/{}  t = {:.3f} s{}  {:.0f} steps/s  {:.1f} s left",
             label_, steps_done, total_steps_, steps_done * step_s_, where, rate, left);
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressLine::Finish() {
  if (drawn_) fmt::print(stderr, "\r\033[K");
  drawn_ = false;
}

}  // namespace kneecosim
