#include "dds/round_trace.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>

namespace kneecosim::dds_internal {

namespace {

double Microseconds(RoundTrace::Clock::duration duration) {
  return std::chrono::duration<double, std::micro>(duration).count();
}

std::string JsonArray(const std::vector<double>& values) {
  std::string text = "[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    text += fmt::format("{}{:.1f}", i == 0 ? "" : ",", values[i]);
  }
  return text + "]";
}

}  // namespace

RoundTrace::RoundTrace() {
  if (const char* folder = std::getenv("KNEECOSIM_ROUND_TRACE"); folder != nullptr) {
    folder_ = folder;
  }
}

void RoundTrace::PublishBegins() {
  if (!on()) return;
  publish_begun_ = Clock::now();
  if (last_publish_begun_ != Clock::time_point{}) {
    cycle_us_.push_back(Microseconds(publish_begun_ - last_publish_begun_));
    if (await_returned_ > last_publish_begun_) {
      compute_us_.push_back(Microseconds(publish_begun_ - await_returned_));
    }
  }
  last_publish_begun_ = publish_begun_;
}

void RoundTrace::PublishEnds() {
  if (on()) publish_us_.push_back(Microseconds(Clock::now() - publish_begun_));
}

void RoundTrace::AwaitReturned() {
  if (on()) await_returned_ = Clock::now();
}

void RoundTrace::Delivered(std::int64_t source_realtime_ns) {
  if (!on()) return;
  timespec now{};
  ::clock_gettime(CLOCK_REALTIME, &now);
  const std::int64_t now_ns = static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
  std::lock_guard lock(delivery_mutex_);
  delivery_us_.push_back(static_cast<double>(now_ns - source_realtime_ns) / 1000.0);
}

void RoundTrace::Woke() {
  if (on() && notified_at_ != Clock::time_point{}) {
    wake_us_.push_back(Microseconds(Clock::now() - notified_at_));
  }
}

void RoundTrace::Write(const std::string& role) const {
  if (!on()) return;
  const std::string path = fmt::format("{}/{}-{}.json", folder_, role, ::getpid());
  std::ofstream out(path);
  std::lock_guard lock(delivery_mutex_);
  out << fmt::format(
      "{{\"role\": \"{}\", \"publish_us\": {}, \"compute_us\": {}, \"cycle_us\": {}, "
      "\"wake_us\": {}, \"delivery_us\": {}}}\n",
      role, JsonArray(publish_us_), JsonArray(compute_us_), JsonArray(cycle_us_),
      JsonArray(wake_us_), JsonArray(delivery_us_));
  if (!out) std::fprintf(stderr, "KNEECOSIM_ROUND_TRACE: cannot write %s\n", path.c_str());
}

}  // namespace kneecosim::dds_internal
