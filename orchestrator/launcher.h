#pragma once
/// @file
/// `kneecosim run --transport dds`: the four processes (orchestrator, left leg, right leg,
/// crank) started on localhost from the executables next to this one, SIGINT, SIGTERM and SIGHUP
/// forwarded to them, every child reaped (stragglers killed after a grace period).

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "dds/dds_options.h"
#include "runtime/messages.h"

namespace kneecosim {

/// The folder of the running executable (/proc/self/exe), where the kneecosim executables are.
std::filesystem::path ExecutableFolder();

/// "kneecosim-left-leg", "kneecosim-right-leg", "kneecosim-crank".
std::string ParticipantExecutable(Role role);

/// The argument list of a participant process.
std::vector<std::string> ParticipantArguments(Role role, const DdsOptions& options);

/// `--security DIR` (absolute) and `--discovery-server HOST:PORT` as set in `options`, for the
/// orchestrator and participant command lines (docs/multihost.md).
std::vector<std::string> MultihostArguments(const DdsOptions& options);

/// Child processes of this process, spawned and reaped together.
class ChildProcesses {
 public:
  /// Blocks SIGCHLD, and with `wait_for_stop_signals` SIGINT, SIGTERM and SIGHUP, in this thread
  /// (they are waited for in WaitAll), restoring the mask on destruction; children start with the
  /// default mask and dispositions. Without it the stop signals go to the handlers of
  /// process/signals.h (an in-process orchestrator that must see them while stepping).
  explicit ChildProcesses(bool wait_for_stop_signals = true);
  /// Kills (SIGKILL) and reaps any child still running.
  ~ChildProcesses();
  ChildProcesses(const ChildProcesses&) = delete;
  ChildProcesses& operator=(const ChildProcesses&) = delete;

  /// Starts `arguments[0]` (a path) with `arguments`; `name` is for messages. Throws Error.
  pid_t Spawn(const std::string& name, const std::vector<std::string>& arguments);

  /// Waits until every child has exited. A SIGINT, SIGTERM or SIGHUP received meanwhile (or
  /// recorded by process/signals.h) is forwarded to every child. Once `primary` (if set)
  /// has exited, the others get `grace` to follow, then SIGTERM, then SIGKILL after 2 s more.
  /// Returns the exit status of `primary` (or of the first child that failed when no primary): 0
  /// ok, its exit code, 1 if killed by a signal.
  int WaitAll(std::optional<pid_t> primary, std::chrono::milliseconds grace);

  /// While `primary` runs, a child other than it that is killed by a signal (kill -9, a crash)
  /// is started again with the same arguments, at most `count` times in all
  /// (docs/faults.md: the orchestrator takes the new process in its place).
  void RestartKilledChildren(int count) { restarts_left_ = count; }

  /// True if SIGINT, SIGTERM or SIGHUP was received during WaitAll.
  bool interrupted() const { return interrupted_; }

  /// How `pid` ended ("exited with status 1", "was killed by SIGKILL"), or "" if it is running
  /// or unknown.
  std::string DescribeExit(pid_t pid) const;

 private:
  struct Child {
    pid_t pid;
    std::string name;
    std::optional<int> status;
    std::vector<std::string> arguments;
  };
  void Reap();
  bool PrimaryRunning() const;
  void SignalAll(int signal);

  sigset_t blocked_, previous_;
  std::vector<Child> children_;
  bool interrupted_ = false;
  std::optional<pid_t> primary_;
  int restarts_left_ = 0;
};

/// What `kneecosim run --transport dds` passes on to the orchestrator.
struct DdsLaunch {
  std::filesystem::path scenario_file;
  std::vector<std::string> overrides;
  std::filesystem::path out_folder;  ///< already created (empty) by the caller
  DdsOptions options;                ///< run_id set
  std::int64_t grant_lead = 0;       ///< 0: the orchestrator's default
  bool no_plots = false;
  double checkpoint_interval_s = 1.0;
  /// Go on from the folder's checkpoint (kneecosim resume) instead of starting a new run.
  bool resume = false;
};

/// Runs the four processes; returns the orchestrator's exit status (0 ok, 1 run failure).
int LaunchDdsRun(const DdsLaunch& launch);

}  // namespace kneecosim
