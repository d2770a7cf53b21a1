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
  const auto now = std::chrono::steady_clock::now();
  // A terminal gets one redrawn line; a pipe or file a plain line every few seconds (a log read
  // through `| tee` shows the run is alive), none for a run shorter than that.
  const auto period = enabled_ ? std::chrono::milliseconds(200) : kPlainLinePeriod;
  const bool due = now - last_draw_ >= period;
  const bool last = steps_done >= total_steps_;
  if (enabled_ ? !due && !last : !due || last) return;
  last_draw_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double rate = elapsed > 0 ? steps_done / elapsed : 0.0;
  const double left = rate > 0 ? (total_steps_ - steps_done) / rate : 0.0;
  const std::string where =
      window >= 0 ? fmt::format("  window {} iteration {}", window, iteration) : std::string();
  const std::string text =
      fmt::format("{}: step {}/{}  t = {:.3f} s{}  {:.0f} steps/s  {:.1f} s left", label_,
                  steps_done, total_steps_, steps_done * step_s_, where, rate, left);
  if (enabled_) {
    fmt::print(stderr, "\r\033[K{}", text);
    drawn_ = true;
  } else {
    fmt::print(stderr, "{}\n", text);
  }
  std::fflush(stderr);
}

void ProgressLine::Finish() {
  if (drawn_) fmt::print(stderr, "\r\033[K");
  drawn_ = false;
}

}  // namespace kneecosim
