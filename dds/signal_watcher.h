#pragma once
/// @file
/// SIGINT, SIGTERM and SIGHUP (a closed terminal) turned into a callback on an ordinary thread, so
/// that a signal can stop a run by the same path as any other failure (a flag under a mutex and a
/// condition variable) instead of from an async-signal context.

#include <csignal>
#include <functional>
#include <mutex>
#include <thread>

namespace kneecosim {

class SignalWatcher {
 public:
  /// Blocks SIGINT, SIGTERM and SIGHUP in the calling thread and every thread it creates
  /// afterwards: construct it in main before anything starts a thread (a DDS participant does).
  SignalWatcher();
  /// Wakes and joins the watcher thread; the signals stay blocked.
  ~SignalWatcher();
  SignalWatcher(const SignalWatcher&) = delete;
  SignalWatcher& operator=(const SignalWatcher&) = delete;

  /// Calls `handler(signal)` (on the watcher thread) for every SIGINT, SIGTERM or SIGHUP, including
  /// one that arrived before the handler was set.
  void SetHandler(std::function<void(int signal)> handler);

  /// The last signal received, 0 if none.
  int received() const;

 private:
  void Watch();

  sigset_t signals_;
  mutable std::mutex mutex_;
  std::function<void(int)> handler_;
  int received_ = 0;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace kneecosim
