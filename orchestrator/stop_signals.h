#pragma once
/// @file
/// SIGINT, SIGTERM and SIGHUP for the runs that `kneecosim` steps in its own process (inproc,
/// monolithic, the points of a sweep): the handler only records the signal (async-signal-safe);
/// the stepping loop looks at it through its progress callback (every 256 steps, every window)
/// and stops by throwing, so the run ends on the ordinary error path: an aborted run.json, the
/// partial trajectory, exit 1. A second stop signal ends the process at once.

#include <chrono>

namespace kneecosim {

/// Installs the handlers for SIGINT, SIGTERM and SIGHUP. Call it once, early in main.
void InstallStopSignalHandlers();

/// The first stop signal received (SIGINT, SIGTERM or SIGHUP), 0 if none.
int StopSignalReceived();

/// Throws Error("interrupted by SIGINT (Interrupt)") if a stop signal was received.
void ThrowIfStopRequested();

/// Waits until `deadline` or until a stop signal arrives, whichever comes first (a paced run's
/// wait between grants: a stop must end it at once, at any pace), then ThrowIfStopRequested().
/// The handler wakes it through a pipe (write() is async-signal-safe).
void WaitUntilOrStopped(std::chrono::steady_clock::time_point deadline);

}  // namespace kneecosim
