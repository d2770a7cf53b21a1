#include "orchestrator/output.h"

#include <fmt/chrono.h>
#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "model/errors.h"

extern char** environ;

namespace kneecosim {

namespace fs = std::filesystem;

std::string UtcTimestamp() {
  return fmt::format("{:%Y-%m-%dT%H:%M:%SZ}", fmt::gmtime(std::time(nullptr)));
}

std::string HostName() {
  char name[256] = {};
  gethostname(name, sizeof(name) - 1);
  return name;
}

std::string SafeFolderName(const std::string& text) {
  std::string name;
  for (const char c : text.substr(0, 100)) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                       c == '.' || c == '_' || c == '-';
    name += plain ? c : '_';
  }
  // Never ".", "..", a hidden name or an option-looking one.
  for (char& c : name) {
    if (c != '.' && c != '-') break;
    c = '_';
  }
  return name.empty() ? "run" : name;
}

std::string HumanBytes(double bytes) {
  const char* units[] = {"bytes", "kB", "MB", "GB", "TB", "PB"};
  int unit = 0;
  while (bytes >= 1000.0 && unit < 5) {
    bytes /= 1000.0;
    ++unit;
  }
  return unit == 0 ? fmt::format("{:.0f} {}", bytes, units[unit])
                   : fmt::format("{:.{}f} {}", bytes, bytes < 10 ? 1 : 0, units[unit]);
}

void CheckOutputFits(const fs::path& requested, std::int64_t rows, const std::string& source) {
  const double needed = static_cast<double>(rows) * kTrajectoryBytesPerRow;
  // The folder the output goes to does not exist yet: ask its nearest existing ancestor.
  std::error_code error;
  fs::path where = fs::absolute(requested.empty() ? fs::path("runs") : requested, error);
  while (!where.empty() && !fs::exists(where, error) && where != where.root_path()) {
    where = where.parent_path();
  }
  const std::string option =
      requested.empty() ? std::string("runs/") : "--out " + requested.string();
  if (fs::exists(where, error) && !fs::is_directory(where, error)) {
    throw ConfigError(
        fmt::format("{}: {} is a file, not a folder; choose a folder you can write in", option,
                    where.string()));
  }
  const fs::space_info space = fs::space(where, error);
  // A folder of a pseudo file system (/proc, /sys: no capacity at all) or one this user may not
  // write in: saying it has no free space would send the user the wrong way.
  if (!error && space.capacity == 0) {
    throw ConfigError(fmt::format(
        "{}: cannot create a folder in {}: not writable (a pseudo file system); choose a folder "
        "you can write in",
        option, where.string()));
  }
  if (::access(where.c_str(), W_OK | X_OK) != 0) {
    throw ConfigError(
        fmt::format("{}: cannot create a folder in {}: {}; choose a folder you can "
                    "write in",
                    option, where.string(), std::strerror(errno)));
  }
  if (error) return;  // nothing to compare with: let the run find out
  const double available = static_cast<double>(space.available);
  const std::string estimate =
      fmt::format("about {} of output ({} rows of trajectory.csv at about {} bytes each)",
                  HumanBytes(needed), rows, kTrajectoryBytesPerRow);
  if (needed > available) {
    throw ConfigError(fmt::format(
        "{}: the run would write {}, but {} has {} free: shorten cosim.t_end or raise cosim.step",
        source, estimate, where.string(), HumanBytes(available)));
  }
  if (needed > 1e9) {
    fmt::print(stderr, "kneecosim: {}: this run writes {} into {} ({} free)\n", source, estimate,
               where.string(), HumanBytes(available));
    std::fflush(stderr);
  }
}

fs::path CreateOutputFolder(const fs::path& requested, const std::string& name, bool out_optional) {
  std::error_code error;
  if (!requested.empty()) {
    if (fs::exists(requested)) {
      throw ConfigError(
          fmt::format("--out {}: the folder already exists; kneecosim never writes over "
                      "an earlier run: choose a new folder{}",
                      requested.string(), out_optional ? " or leave --out away" : ""));
    }
    if (requested.has_parent_path()) fs::create_directories(requested.parent_path(), error);
    if (!fs::create_directory(requested, error)) {
      throw ConfigError(fmt::format("--out {}: cannot create the folder: {}", requested.string(),
                                    error ? error.message() : "it appeared meanwhile"));
    }
    return requested;
  }
  const fs::path base = fs::path("runs") / fmt::format("{}-{:%Y%m%d-%H%M%S}", SafeFolderName(name),
                                                       fmt::gmtime(std::time(nullptr)));
  fs::create_directories(base.parent_path(), error);
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const fs::path candidate =
        attempt == 0 ? base : fs::path(fmt::format("{}-{}", base.string(), attempt));
    if (fs::create_directory(candidate, error)) return candidate;
    if (error)
      throw Error(fmt::format("cannot create the output folder {}: {}", candidate.string(),
                              error.message()));
  }
  throw Error("cannot find a free output folder name under runs/");
}

TrajectoryWriter::TrajectoryWriter(const fs::path& folder) : folder_(folder) {
  out_.open(folder_ / "trajectory.csv.partial", std::ios::binary | std::ios::trunc);
  if (!out_)
    throw Error(fmt::format("cannot write {}", (folder_ / "trajectory.csv.partial").string()));
  buffer_ = std::string(kTrajectoryHeader) + "\n";
}

TrajectoryWriter::TrajectoryWriter(const fs::path& folder, std::int64_t rows, std::uint64_t bytes)
    : folder_(folder), rows_(rows), flushed_(bytes) {
  const fs::path partial = folder_ / "trajectory.csv.partial";
  std::error_code error;
  const std::uintmax_t size = fs::file_size(partial, error);
  if (error) throw Error(fmt::format("cannot resume: {}: {}", partial.string(), error.message()));
  if (size < bytes) {
    throw Error(
        fmt::format("cannot resume: {} has {} bytes, the checkpoint says its first {} rows "
                    "take {}",
                    partial.string(), size, rows, bytes));
  }
  fs::resize_file(partial, bytes);
  out_.open(partial, std::ios::binary | std::ios::app);
  if (!out_) throw Error(fmt::format("cannot write {}", partial.string()));
}

void TrajectoryWriter::Write(const TrajectoryRow& row) {
  buffer_ += FormatRow(row);
  ++rows_;
  if (buffer_.size() > (1u << 16)) {
    out_ << buffer_;
    flushed_ += buffer_.size();
    buffer_.clear();
  }
}

void TrajectoryWriter::Flush() {
  out_ << buffer_;
  flushed_ += buffer_.size();
  buffer_.clear();
  out_.flush();
  if (!out_)
    throw Error(fmt::format("writing {} failed", (folder_ / "trajectory.csv.partial").string()));
}

fs::path TrajectoryWriter::Abandon() {
  out_ << buffer_;
  flushed_ += buffer_.size();
  buffer_.clear();
  out_.flush();
  return folder_ / "trajectory.csv.partial";
}

fs::path TrajectoryWriter::Commit() {
  Abandon();
  out_.close();
  if (!out_)
    throw Error(fmt::format("writing {} failed", (folder_ / "trajectory.csv.partial").string()));
  fs::rename(folder_ / "trajectory.csv.partial", folder_ / "trajectory.csv");
  return folder_ / "trajectory.csv";
}

void WriteRunJson(const fs::path& folder, const nlohmann::ordered_json& json) {
  const fs::path temporary = folder / "run.json.partial";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    out << json.dump(2) << "\n";
    if (!out) throw Error(fmt::format("cannot write {}", temporary.string()));
  }
  fs::rename(temporary, folder / "run.json");
}

void ForEachTrajectoryRow(const fs::path& csv,
                          const std::function<void(std::size_t, const TrajectoryRow&)>& on_row) {
  std::ifstream in(csv);
  if (!in) throw Error("cannot read " + csv.string());
  std::string line;
  std::getline(in, line);
  std::size_t index = 0;
  while (std::getline(in, line)) {
    TrajectoryRow r;
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &r.t_s, &r.left_q,
                    &r.left_qdot, &r.left_torque, &r.right_q, &r.right_qdot, &r.right_torque,
                    &r.crank_theta, &r.crank_omega) != 9) {
      throw Error(fmt::format("{}: malformed row {}", csv.string(), index + 2));
    }
    on_row(index++, r);
  }
}

std::vector<TrajectoryRow> ReadTrajectory(const fs::path& csv) {
  std::vector<TrajectoryRow> rows;
  ForEachTrajectoryRow(csv,
                       [&rows](std::size_t, const TrajectoryRow& row) { rows.push_back(row); });
  return rows;
}

namespace {

std::string PlotScript() {
  const char* script_override = std::getenv("KNEECOSIM_PLOT_SCRIPT");
  return script_override != nullptr ? script_override : KNEECOSIM_PLOT_SCRIPT;
}

}  // namespace

PlotServer::PlotServer() {
  int sockets[2] = {-1, -1};
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sockets) != 0) {
    fmt::print(stderr, "kneecosim: plots skipped: socketpair: {}\n", std::strerror(errno));
    return;
  }
  // The child's end becomes its fd 3 (dup2 clears close-on-exec there); stdout and stderr stay
  // the user's, so matplotlib's warnings cannot garble the answers.
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, sockets[1], 3);
  std::vector<std::string> argv_strings = {KNEECOSIM_PYTHON, PlotScript(), "serve", "--fd", "3"};
  std::vector<char*> argv;
  for (std::string& argument : argv_strings) argv.push_back(argument.data());
  argv.push_back(nullptr);
  const int spawned = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(sockets[1]);
  if (spawned != 0) {
    fmt::print(stderr, "kneecosim: plots skipped: cannot start {}: {}\n", argv[0],
               std::strerror(spawned));
    close(sockets[0]);
    pid_ = -1;
    return;
  }
  socket_ = sockets[0];
}

PlotServer::~PlotServer() { Stop(); }

void PlotServer::Stop() {
  if (socket_ >= 0) close(socket_);
  socket_ = -1;
  if (pid_ > 0) {
    // Every figure it answered is complete (renamed into place); anything else is not wanted.
    // SIGKILL: the child inherits this thread's signal mask, which may block SIGTERM.
    kill(pid_, SIGKILL);
    int status = 0;
    while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
  }
  pid_ = -1;
}

bool PlotServer::Draw(const PlotCommand& command) {
  std::lock_guard lock(mutex_);
  if (socket_ < 0) return false;
  const std::string request = nlohmann::json(command.arguments).dump() + "\n";
  std::size_t sent = 0;
  while (sent < request.size()) {
    const ssize_t n = send(socket_, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      fmt::print(stderr, "kneecosim: plots skipped: the plotting process is gone ({})\n",
                 std::strerror(errno));
      Stop();
      return false;
    }
    sent += static_cast<std::size_t>(n);
  }
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::milliseconds(kDrawTimeoutMs);
  while (received_.find('\n') == std::string::npos) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    pollfd waiting{socket_, POLLIN, 0};
    const int ready = left.count() > 0 ? poll(&waiting, 1, static_cast<int>(left.count())) : 0;
    if (ready < 0 && errno == EINTR) continue;
    if (ready == 0) {
      fmt::print(stderr,
                 "kneecosim: plotting {} took more than {} s: plotting process killed; the run's "
                 "data are complete\n",
                 command.arguments.empty() ? "" : command.arguments[0], kDrawTimeoutMs / 1000);
      Stop();
      return false;
    }
    char buffer[256];
    const ssize_t n = ready > 0 ? recv(socket_, buffer, sizeof(buffer), 0) : -1;
    if (n <= 0) {
      fmt::print(stderr,
                 "kneecosim: plotting failed (the plotting process {} ended); the run's "
                 "data are complete\n",
                 PlotScript());
      Stop();
      return false;
    }
    received_.append(buffer, static_cast<std::size_t>(n));
  }
  const std::string answer = received_.substr(0, received_.find('\n'));
  received_.erase(0, answer.size() + 1);
  if (answer != "ok") {
    fmt::print(stderr, "kneecosim: plotting failed ({} {}); the run's data are complete\n",
               PlotScript(), command.arguments.empty() ? "" : command.arguments[0]);
    return false;
  }
  return true;
}

namespace {

/// Starts `argv` and waits for it, at most `timeout` (then it is killed); false (after saying
/// why) unless it exits 0. The wait is a poll on the child's pidfd: no polling loop.
bool SpawnAndWait(std::vector<std::string> argv_strings, const std::string& what,
                  std::chrono::seconds timeout) {
  std::vector<char*> argv;
  for (std::string& argument : argv_strings) argv.push_back(argument.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (const int error = posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ);
      error != 0) {
    fmt::print(stderr, "kneecosim: plots skipped: cannot start {}: {}\n", argv[0],
               std::strerror(error));
    return false;
  }
  const int pidfd = static_cast<int>(syscall(SYS_pidfd_open, pid, 0));
  if (pidfd >= 0) {
    pollfd exited{pidfd, POLLIN, 0};
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    int ready = 0;
    do {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      ready = left.count() > 0 ? poll(&exited, 1, static_cast<int>(left.count())) : 0;
    } while (ready < 0 && errno == EINTR);
    close(pidfd);
    if (ready == 0) {
      kill(pid, SIGKILL);
      fmt::print(stderr,
                 "kneecosim: {} took more than {} s and was killed; the run's data are "
                 "complete\n",
                 what, timeout.count());
    }
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    fmt::print(stderr, "kneecosim: plotting failed ({}); the run's data are complete\n", what);
    return false;
  }
  return true;
}

}  // namespace

bool DrawTrajectoryPlot(const fs::path& csv, const fs::path& png, const std::string& title,
                        bool crank) {
  std::vector<std::string> argv = {
      KNEECOSIM_PLOT_EXECUTABLE, "--csv", csv.string(), "--out", png.string(), "--title", title};
  if (crank) argv.push_back("--crank");
  return SpawnAndWait(std::move(argv), KNEECOSIM_PLOT_EXECUTABLE, kTrajectoryPlotTimeout);
}

bool RunPlotScript(const PlotCommand& command) {
  const std::string script = PlotScript();
  std::vector<std::string> argv = {KNEECOSIM_PYTHON, script};
  argv.insert(argv.end(), command.arguments.begin(), command.arguments.end());
  return SpawnAndWait(std::move(argv), std::string(KNEECOSIM_PYTHON) + " " + script,
                      command.timeout);
}

}  // namespace kneecosim
