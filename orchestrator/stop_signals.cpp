#include "orchestrator/stop_signals.h"

#include <fmt/format.h>

#include <csignal>
#include <cstring>

#include "model/errors.h"

namespace kneecosim {

namespace {

volatile std::sig_atomic_t received_signal = 0;

void OnStopSignal(int signal) {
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
  struct sigaction action {};
  action.sa_handler = OnStopSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  for (const int signal : {SIGINT, SIGTERM, SIGHUP}) sigaction(signal, &action, nullptr);
}

int StopSignalReceived() { return received_signal; }

void ThrowIfStopRequested() {
  const int signal = received_signal;
  if (signal == 0) return;
  throw Error(fmt::format("interrupted by {} ({})", SignalName(signal), strsignal(signal)));
}

}  // namespace kneecosim
