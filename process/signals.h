#pragma once
/// @file
/// SIGINT, SIGTERM and SIGHUP, one mechanism for every executable: an async-signal-safe handler
/// records the first stop signal and wakes whoever waits for one (a pipe per waiter kind). A run
/// stepped in this process looks at it through its progress callback (every 256 steps, every
/// window) and stops by throwing, so it ends on the ordinary error path: an aborted run.json,
/// the partial trajectory, exit 1. A DDS node is told through a StopSubscription and stops the
/// same way (its waits throw).

#include <chrono>
#include <functional>

namespace kneecosim {

/// What a second stop signal does.
enum class SecondStopSignal {
  kEndsProcess,  ///< the user wants out now: the default action (kneecosim's own runs)
  kDelivered,    ///< like the first (a DDS process, which must tell its peers before it exits)
};

/// Installs the handlers for SIGINT, SIGTERM and SIGHUP. Call it once, early in main.
void InstallStopSignalHandlers(SecondStopSignal second = SecondStopSignal::kEndsProcess);

/// The first stop signal received (SIGINT, SIGTERM or SIGHUP), 0 if none.
int StopSignalReceived();

/// Throws Error("interrupted by SIGINT (Interrupt)") if a stop signal was received.
void ThrowIfStopRequested();

/// Waits until `deadline` or until a stop signal arrives, whichever comes first (a paced run's
/// wait between grants: a stop must end it at once, at any pace), then ThrowIfStopRequested().
void WaitUntilOrStopped(std::chrono::steady_clock::time_point deadline);

/// While it lives, `on_stop(signal)` is called on a thread of its own for every stop signal,
/// one that came before it was made included (at once, then). The handlers must be installed.
class StopSubscription {
 public:
  explicit StopSubscription(std::function<void(int signal)> on_stop);
  /// Once it returns, `on_stop` is not running and is not called again.
  ~StopSubscription();
  StopSubscription(const StopSubscription&) = delete;
  StopSubscription& operator=(const StopSubscription&) = delete;

 private:
  std::function<void(int)> on_stop_;
};

}  // namespace kneecosim
