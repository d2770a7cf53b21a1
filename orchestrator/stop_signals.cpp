#include "orchestrator/stop_signals.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>

#include "model/errors.h"

namespace kneecosim {

namespace {

volatile std::sig_atomic_t received_signal = 0;
/// The handler writes a byte here; WaitUntilOrStopped polls the read end.
int wake_pipe[2] = {-1, -1};

void OnStopSignal(int signal) {
  if (wake_pipe[1] >= 0) {
    const int saved = errno;
    const char byte = 1;
    [[maybe_unused]] const ssize_t ignored = write(wake_pipe[1], &byte, 1);
    errno = saved;
  }
  if (received_signal != 0) {
    // Asked twice: the user wants out now (both calls are async-signal-safe).
    std::signal(signal, SIG_DFL);
    std::raise(signal);
    return;
  }
  received_signal = signal;
}

const char* SignalName(int signal) {
  switch (signal) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
  }
  return "a signal";
}

}  // namespace

void InstallStopSignalHandlers() {
  if (wake_pipe[0] < 0 && pipe2(wake_pipe, O_CLOEXEC | O_NONBLOCK) != 0) {
    wake_pipe[0] = wake_pipe[1] = -1;  // WaitUntilOrStopped then waits in short slices
  }
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  for (const int signal : {SIGINT, SIGTERM, SIGHUP}) sigaction(signal, &action, nullptr);
}

int StopSignalReceived() { return received_signal; }

void WaitUntilOrStopped(std::chrono::steady_clock::time_point deadline) {
  using namespace std::chrono;
  while (received_signal == 0) {
    const auto now = steady_clock::now();
    if (now >= deadline) break;
    // Whole milliseconds, rounded up, at most a minute a call (an int; a long wait loops).
    const auto left = ceil<milliseconds>(deadline - now).count();
    const int timeout = static_cast<int>(std::min<long long>(left, 60'000));
    if (wake_pipe[0] < 0) {
      // No pipe (pipe2 failed): waits of at most 50 ms, each followed by a look at the flag.
      poll(nullptr, 0, std::min(timeout, 50));
      continue;
    }
    pollfd wake{wake_pipe[0], POLLIN, 0};
    poll(&wake, 1, timeout);
  }
  ThrowIfStopRequested();
}

void ThrowIfStopRequested() {
  const int signal = received_signal;
  if (signal == 0) return;
  throw Error(fmt::format("interrupted by {} ({})", SignalName(signal), strsignal(signal)));
}

}  // namespace kneecosim
