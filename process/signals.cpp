#include "process/signals.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "model/errors.h"

namespace kneecosim {

namespace {

volatile std::sig_atomic_t received_signal = 0;
/// Stop signals received so far (the subscriptions' thread calls its handlers once for each).
volatile std::sig_atomic_t signal_count = 0;
volatile std::sig_atomic_t second_ends_process = 1;
/// The handler writes a byte to both: WaitUntilOrStopped polls the first, the subscriptions'
/// thread reads the second.
int wait_pipe[2] = {-1, -1};
int subscription_pipe[2] = {-1, -1};

void Wake(int fd) {
  if (fd < 0) return;
  const char byte = 1;
  [[maybe_unused]] const ssize_t ignored = write(fd, &byte, 1);
}

void OnStopSignal(int signal) {
  const int saved = errno;
  if (received_signal != 0 && second_ends_process != 0) {
    // Asked twice: the user wants out now (both calls are async-signal-safe).
    std::signal(signal, SIG_DFL);
    std::raise(signal);
    errno = saved;
    return;
  }
  if (received_signal == 0) received_signal = signal;
  signal_count = signal_count + 1;
  Wake(wait_pipe[1]);
  Wake(subscription_pipe[1]);
  errno = saved;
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

/// The subscriptions and the thread that calls them.
struct Subscriptions {
  std::mutex mutex;
  std::vector<std::function<void(int)>*> handlers;
  bool started = false;
  int delivered = 0;  ///< signals handed to the handlers

  /// Calls every handler for each signal not handed out yet (mutex held).
  void DeliverLocked() {
    while (delivered < signal_count) {
      ++delivered;
      for (auto* handler : handlers) (*handler)(received_signal);
    }
  }

  void Watch() {
    while (true) {
      pollfd wake{subscription_pipe[0], POLLIN, 0};
      // Bounded: the flag is looked at again at least every half second.
      poll(&wake, 1, 500);
      char bytes[16];
      while (read(subscription_pipe[0], bytes, sizeof bytes) > 0) {
      }
      std::lock_guard lock(mutex);
      DeliverLocked();
    }
  }
};

Subscriptions& TheSubscriptions() {
  static Subscriptions* subscriptions = new Subscriptions;  // lives as long as its thread
  return *subscriptions;
}

}  // namespace

void InstallStopSignalHandlers(SecondStopSignal second) {
  second_ends_process = second == SecondStopSignal::kEndsProcess ? 1 : 0;
  for (int* pipe_fds : {wait_pipe, subscription_pipe}) {
    if (pipe_fds[0] < 0 && pipe2(pipe_fds, O_CLOEXEC | O_NONBLOCK) != 0) {
      pipe_fds[0] = pipe_fds[1] = -1;  // the waits then look at the flag in short slices
    }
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
    if (wait_pipe[0] < 0) {
      // No pipe (pipe2 failed): waits of at most 50 ms, each followed by a look at the flag.
      poll(nullptr, 0, std::min(timeout, 50));
      continue;
    }
    pollfd wake{wait_pipe[0], POLLIN, 0};
    poll(&wake, 1, timeout);
  }
  ThrowIfStopRequested();
}

void ThrowIfStopRequested() {
  const int signal = received_signal;
  if (signal == 0) return;
  throw Error(fmt::format("interrupted by {} ({})", SignalName(signal), strsignal(signal)));
}

StopSubscription::StopSubscription(std::function<void(int signal)> on_stop)
    : on_stop_(std::move(on_stop)) {
  Subscriptions& subscriptions = TheSubscriptions();
  std::lock_guard lock(subscriptions.mutex);
  if (!subscriptions.started) {
    subscriptions.started = true;
    subscriptions.delivered = signal_count;
    std::thread([&subscriptions] { subscriptions.Watch(); }).detach();  // until the process ends
  }
  // A signal that came before: this handler hears it at once.
  if (received_signal != 0) on_stop_(received_signal);
  subscriptions.handlers.push_back(&on_stop_);
}

StopSubscription::~StopSubscription() {
  Subscriptions& subscriptions = TheSubscriptions();
  std::lock_guard lock(subscriptions.mutex);
  std::erase(subscriptions.handlers, &on_stop_);
}

}  // namespace kneecosim
