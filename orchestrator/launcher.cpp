#include "orchestrator/launcher.h"

#include <fmt/format.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "config/scenario_loader.h"
#include "dds/shm_cleanup.h"
#include "model/errors.h"
#include "orchestrator/output.h"
#include "orchestrator/run_kind.h"
#include "process/signals.h"

extern char** environ;

namespace kneecosim {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::chrono::milliseconds kKillDelay{2000};
constexpr std::chrono::milliseconds kWaitSlice{500};

int ExitCode(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 1;
}

/// How a child ended, as a verb phrase: "exited with status 1", "was killed by SIGKILL".
std::string DescribeStatus(int status) {
  if (WIFEXITED(status)) return fmt::format("exited with status {}", WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const char* name = sigabbrev_np(WTERMSIG(status));
    return name != nullptr ? fmt::format("was killed by SIG{}", name)
                           : fmt::format("was killed by signal {}", WTERMSIG(status));
  }
  return "stopped";
}

/// Complete rows (lines ending in a newline, the header not counted) of a trajectory file.
std::int64_t CompleteRows(const fs::path& csv) {
  std::ifstream in(csv, std::ios::binary);
  std::int64_t newlines = 0;
  char c = 0;
  while (in.get(c)) newlines += c == '\n' ? 1 : 0;
  return std::max<std::int64_t>(newlines - 1, 0);
}

/// The orchestrator ended without writing run.json (killed, or it crashed): the launcher writes
/// it, so the folder still says what happened and what it holds.
void RecordLostOrchestrator(const DdsLaunch& launch, pid_t pid, const std::string& how) {
  const fs::path folder = launch.out_folder;
  const fs::path partial = folder / "trajectory.csv.partial";
  if (fs::exists(folder / "run.json") || !fs::exists(partial)) return;
  const std::int64_t rows = CompleteRows(partial);
  const std::string last_row = rows > 0 ? fmt::format("step {}", rows - 1) : std::string("none");
  const std::string reason = fmt::format(
      "kneecosim-orchestrator (pid {}) {} before it wrote the run record; the participants "
      "stopped on losing it; last complete trajectory row written: {}",
      pid, how, last_row);
  nlohmann::ordered_json json;
  json["scenario_file"] = launch.scenario_file.string();
  json["overrides"] = launch.overrides;
  json["mode"] = RunModeName(RunMode::kCosim);
  json["transport"] = RunTransportName(RunTransport::kDds);
  json["run_id"] = launch.options.run_id;
  json["steps"] = rows > 0 ? rows - 1 : 0;
  json["rows"] = rows;
  json["trajectory"] = partial.filename().string();
  json["trajectory_sha256"] = Sha256OfFile(partial);
  json["status"] = "aborted";
  json["reason"] = reason;
  json["recorded_by"] = "kneecosim (launcher)";
  WriteRunJson(folder, json);
  fmt::print(stderr, "kneecosim: run aborted: {}\npartial output kept in {}\n", reason,
             folder.string());
  if (fs::exists(folder / "checkpoint")) {
    fmt::print(stderr, "go on from its checkpoint with: kneecosim resume {}\n", folder.string());
  }
}

}  // namespace

fs::path ExecutableFolder() {
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  if (error) throw Error("cannot read /proc/self/exe: " + error.message());
  return self.parent_path();
}

std::string ParticipantExecutable(Role role) {
  switch (role) {
    case Role::kLeftLeg:
      return "kneecosim-left-leg";
    case Role::kRightLeg:
      return "kneecosim-right-leg";
    case Role::kCrank:
      return "kneecosim-crank";
  }
  return "";
}

std::vector<std::string> MultihostArguments(const DdsOptions& options) {
  std::vector<std::string> arguments;
  if (!options.security_dir.empty()) {
    arguments.insert(
        arguments.end(),
        {"--security", fs::absolute(options.security_dir).lexically_normal().string()});
  }
  if (!options.discovery_server.empty()) {
    arguments.insert(arguments.end(), {"--discovery-server", options.discovery_server});
  }
  return arguments;
}

std::vector<std::string> ParticipantArguments(Role role, const DdsOptions& options) {
  std::vector<std::string> arguments = {(ExecutableFolder() / ParticipantExecutable(role)).string(),
                                        "--domain",
                                        std::to_string(options.domain_id),
                                        "--run-id",
                                        options.run_id,
                                        "--dds-transport",
                                        DdsTransportName(options.transport),
                                        "--join-timeout",
                                        fmt::format("{}", options.join_timeout_s + 5.0),
                                        "--step-timeout",
                                        fmt::format("{}", options.step_timeout_s)};
  if (options.quiet) arguments.push_back("--quiet");
  const std::vector<std::string> multihost = MultihostArguments(options);
  arguments.insert(arguments.end(), multihost.begin(), multihost.end());
  return arguments;
}

ChildProcesses::ChildProcesses(bool wait_for_stop_signals) {
  sigemptyset(&blocked_);
  if (wait_for_stop_signals) {
    sigaddset(&blocked_, SIGINT);
    sigaddset(&blocked_, SIGTERM);
    sigaddset(&blocked_, SIGHUP);
  }
  sigaddset(&blocked_, SIGCHLD);
  pthread_sigmask(SIG_BLOCK, &blocked_, &previous_);
}

ChildProcesses::~ChildProcesses() {
  for (Child& child : children_) {
    if (!child.status) {
      kill(child.pid, SIGKILL);
      int status = 0;
      waitpid(child.pid, &status, 0);
    }
  }
  // Drop a SIGCHLD left pending by the children reaped above before unblocking it.
  sigset_t chld;
  sigemptyset(&chld);
  sigaddset(&chld, SIGCHLD);
  const timespec zero{0, 0};
  while (sigtimedwait(&chld, nullptr, &zero) > 0) {
  }
  pthread_sigmask(SIG_SETMASK, &previous_, nullptr);
}

pid_t ChildProcesses::Spawn(const std::string& name, const std::vector<std::string>& arguments) {
  if (!fs::exists(arguments.at(0))) {
    throw Error(
        fmt::format("cannot start {}: {} does not exist (build every target: cmake "
                    "--build BUILD_DIR)",
                    name, arguments[0]));
  }
  std::vector<char*> argv;
  for (const std::string& argument : arguments) argv.push_back(const_cast<char*>(argument.c_str()));
  argv.push_back(nullptr);
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  sigset_t empty, defaults;
  sigemptyset(&empty);
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  sigaddset(&defaults, SIGHUP);
  sigaddset(&defaults, SIGCHLD);
  posix_spawnattr_setsigmask(&attributes, &empty);
  posix_spawnattr_setsigdefault(&attributes, &defaults);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  pid_t pid = 0;
  const int error = posix_spawn(&pid, argv[0], nullptr, &attributes, argv.data(), environ);
  posix_spawnattr_destroy(&attributes);
  if (error != 0) {
    throw Error(fmt::format("cannot start {} ({}): {}", name, arguments[0], strerror(error)));
  }
  children_.push_back({pid, name, std::nullopt, arguments});
  return pid;
}

bool ChildProcesses::PrimaryRunning() const {
  return primary_ && std::any_of(children_.begin(), children_.end(),
                                 [&](const Child& c) { return c.pid == *primary_ && !c.status; });
}

void ChildProcesses::Reap() {
  std::vector<std::size_t> restart;
  for (std::size_t i = 0; i < children_.size(); ++i) {
    Child& child = children_[i];
    if (child.status) continue;
    int status = 0;
    if (waitpid(child.pid, &status, WNOHANG) == child.pid) {
      child.status = status;
      if (ExitCode(status) != 0) {
        fmt::print(stderr, "kneecosim: {} (pid {}) {}\n", child.name, child.pid,
                   DescribeStatus(status));
      }
      if (WIFSIGNALED(status) && !interrupted_ && primary_ && child.pid != *primary_) {
        restart.push_back(i);
      }
    }
  }
  for (const std::size_t i : restart) {
    if (restarts_left_ <= 0 || !PrimaryRunning()) continue;
    --restarts_left_;
    CleanStaleSharedMemory();  // what the killed process left in /dev/shm
    const std::string name = children_[i].name;
    const pid_t before = children_[i].pid;
    const std::vector<std::string> arguments = children_[i].arguments;
    try {
      const pid_t after = Spawn(name, arguments);
      fmt::print(stderr, "kneecosim: restarted {} (pid {} -> {}; {} restart(s) left)\n", name,
                 before, after, restarts_left_);
    } catch (const std::exception& error) {
      fmt::print(stderr, "kneecosim: cannot restart {}: {}\n", name, error.what());
    }
  }
}

std::string ChildProcesses::DescribeExit(pid_t pid) const {
  for (const Child& child : children_) {
    if (child.pid == pid && child.status) return DescribeStatus(*child.status);
  }
  return "";
}

void ChildProcesses::SignalAll(int signal) {
  for (const Child& child : children_) {
    if (!child.status) kill(child.pid, signal);
  }
}

int ChildProcesses::WaitAll(std::optional<pid_t> primary, std::chrono::milliseconds grace) {
  std::optional<Clock::time_point> term_at, kill_at;
  const auto running = [&] {
    return std::any_of(children_.begin(), children_.end(),
                       [](const Child& c) { return !c.status; });
  };
  primary_ = primary;
  const auto primary_done = [&] {
    return primary && std::any_of(children_.begin(), children_.end(),
                                  [&](const Child& c) { return c.pid == *primary && c.status; });
  };
  Reap();
  while (running()) {
    const timespec slice{0, static_cast<long>(kWaitSlice.count()) * 1'000'000};
    siginfo_t info;
    int signal = sigtimedwait(&blocked_, &info, &slice);
    // A stop signal that went to the flag of process/signals.h instead (another thread
    // took it, or this object does not wait for them) is forwarded once.
    if (signal != SIGINT && signal != SIGTERM && signal != SIGHUP && !interrupted_ &&
        StopSignalReceived() != 0) {
      signal = StopSignalReceived();
    }
    if (signal == SIGINT || signal == SIGTERM || signal == SIGHUP) {
      interrupted_ = true;
      SignalAll(signal);
      if (!term_at) term_at = Clock::now() + grace;
    }
    Reap();
    const auto now = Clock::now();
    if (primary_done() && !term_at) term_at = now + grace;
    if (term_at && now >= *term_at && !kill_at) {
      SignalAll(SIGTERM);
      kill_at = now + kKillDelay;
    }
    if (kill_at && now >= *kill_at) {
      for (const Child& child : children_) {
        if (!child.status) {
          fmt::print(stderr, "kneecosim: {} (pid {}) did not exit; killing it\n", child.name,
                     child.pid);
        }
      }
      SignalAll(SIGKILL);
    }
  }
  for (const Child& child : children_) {
    if (primary && child.pid == *primary) return ExitCode(*child.status);
  }
  for (const Child& child : children_) {
    if (ExitCode(*child.status) != 0) return ExitCode(*child.status);
  }
  return 0;
}

int LaunchDdsRun(const DdsLaunch& launch) {
  const fs::path folder = ExecutableFolder();
  std::vector<std::string> orchestrator = {(folder / "kneecosim-orchestrator").string(),
                                           launch.scenario_file.string()};
  for (const std::string& override_text : launch.overrides) {
    orchestrator.push_back("--set");
    orchestrator.push_back(override_text);
  }
  const std::vector<std::string> rest = {"--out",
                                         fs::absolute(launch.out_folder).string(),
                                         launch.resume ? "--resume" : "--out-created",
                                         "--domain",
                                         std::to_string(launch.options.domain_id),
                                         "--run-id",
                                         launch.options.run_id,
                                         "--dds-transport",
                                         DdsTransportName(launch.options.transport),
                                         "--join-timeout",
                                         fmt::format("{}", launch.options.join_timeout_s),
                                         "--step-timeout",
                                         fmt::format("{}", launch.options.step_timeout_s)};
  orchestrator.insert(orchestrator.end(), rest.begin(), rest.end());
  const std::vector<std::string> multihost = MultihostArguments(launch.options);
  orchestrator.insert(orchestrator.end(), multihost.begin(), multihost.end());
  if (launch.grant_lead > 0) {
    orchestrator.push_back("--grant-lead");
    orchestrator.push_back(std::to_string(launch.grant_lead));
  }
  if (launch.no_plots) orchestrator.push_back("--no-plots");
  if (launch.options.quiet) orchestrator.push_back("--quiet");
  orchestrator.insert(orchestrator.end(),
                      {"--restarts", std::to_string(launch.options.restarts), "--rejoin-timeout",
                       fmt::format("{}", launch.options.rejoin_timeout_s), "--checkpoint-interval",
                       fmt::format("{}", launch.checkpoint_interval_s)});
  if (launch.options.pace > 0.0) {
    orchestrator.push_back("--pace");
    orchestrator.push_back(fmt::format("{}", launch.options.pace));
  }

  ChildProcesses children;
  children.RestartKilledChildren(launch.options.restarts);
  const pid_t primary = children.Spawn("kneecosim-orchestrator", orchestrator);
  for (const Role role : kAllRoles) {
    children.Spawn(ParticipantExecutable(role), ParticipantArguments(role, launch.options));
  }
  // Participants end on their own once the run is over (or within 2 s of losing the
  // orchestrator); after that they are stopped.
  const int status = children.WaitAll(primary, std::chrono::milliseconds(5000));
  if (status != 0) {
    try {
      RecordLostOrchestrator(launch, primary, children.DescribeExit(primary));
    } catch (const std::exception& error) {
      fmt::print(stderr, "kneecosim: cannot write the run record: {}\n", error.what());
    }
  }
  CleanStaleSharedMemory();  // what the killed processes (if any) left behind
  return status;
}

}  // namespace kneecosim
