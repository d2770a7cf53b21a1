#include "dds/signal_watcher.h"

#include <pthread.h>

namespace kneecosim {

namespace {
/// Sent by the destructor to wake the watcher thread.
constexpr int kWakeSignal = SIGUSR2;
}  // namespace

SignalWatcher::SignalWatcher() {
  sigemptyset(&signals_);
  sigaddset(&signals_, SIGINT);
  sigaddset(&signals_, SIGTERM);
  sigaddset(&signals_, SIGHUP);
  sigaddset(&signals_, kWakeSignal);
  pthread_sigmask(SIG_BLOCK, &signals_, nullptr);
  thread_ = std::thread([this] { Watch(); });
}

SignalWatcher::~SignalWatcher() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  pthread_kill(thread_.native_handle(), kWakeSignal);
  thread_.join();
}

void SignalWatcher::SetHandler(std::function<void(int)> handler) {
  std::lock_guard lock(mutex_);
  handler_ = std::move(handler);
  if (received_ != 0 && handler_) handler_(received_);
}

int SignalWatcher::received() const {
  std::lock_guard lock(mutex_);
  return received_;
}

void SignalWatcher::Watch() {
  while (true) {
    int signal = 0;
    if (sigwait(&signals_, &signal) != 0) continue;
    std::lock_guard lock(mutex_);
    if (signal == kWakeSignal) {
      if (stopping_) return;
      continue;
    }
    received_ = signal;
    if (handler_) handler_(signal);
  }
}

}  // namespace kneecosim
