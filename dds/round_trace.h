#pragma once
/// @file
/// Internal to dds/: where a participant's rounds go (docs/benchmarks.md, "Where a round's time
/// goes"). Off unless KNEECOSIM_ROUND_TRACE names a folder; then each participant process
/// writes `<folder>/<role>-<pid>.json` when its run ends: per round (one publish to the next)
/// the time its Write call took, the time it computed (from the wait that brought its last
/// input to its next publish) and the time it waited; per received waveform the delivery
/// latency (the writer's source timestamp to the listener taking it, both CLOCK_REALTIME on
/// one host) and, when the main thread was asleep, the wake-up latency (the listener's notify to
/// the main thread running again). Recording costs two clock reads per event; nothing else
/// changes.

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

namespace kneecosim::dds_internal {

class RoundTrace {
 public:
  using Clock = std::chrono::steady_clock;

  /// On if KNEECOSIM_ROUND_TRACE is set and not empty.
  RoundTrace();
  bool on() const { return !folder_.empty(); }

  /// Around the state writer's Write.
  void PublishBegins();
  void PublishEnds();
  /// AwaitChange returned (with news or a grant).
  void AwaitReturned();
  /// A listener took a waveform written at `source_realtime_ns` (Fast DDS's source timestamp).
  void Delivered(std::int64_t source_realtime_ns);
  /// A listener notified the main thread (lock held by the caller).
  void Notified() { notified_at_ = Clock::now(); }
  /// The main thread woke from a wait (lock held): the latency since the last notify.
  void Woke();

  /// Writes the folder's file for `role` (no-op when off); errors are printed, never thrown.
  void Write(const std::string& role) const;

 private:
  std::string folder_;
  Clock::time_point publish_begun_{}, last_publish_begun_{}, await_returned_{}, notified_at_{};
  std::vector<double> publish_us_, compute_us_, cycle_us_, wake_us_;
  mutable std::mutex delivery_mutex_;  ///< Delivered runs on Fast DDS threads
  std::vector<double> delivery_us_;
};

}  // namespace kneecosim::dds_internal
