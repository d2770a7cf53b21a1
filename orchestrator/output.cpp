#include "orchestrator/output.h"

#include <fmt/chrono.h>
#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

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
  const fs::space_info space = fs::space(where, error);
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

fs::path CreateOutputFolder(const fs::path& requested, const std::string& name) {
  std::error_code error;
  if (!requested.empty()) {
    if (fs::exists(requested)) {
      throw ConfigError(
          fmt::format("--out {}: the folder already exists; kneecosim never writes over "
                      "an earlier run: choose a new folder or leave --out away",
                      requested.string()));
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

void TrajectoryWriter::Write(const TrajectoryRow& row) {
  buffer_ += FormatRow(row);
  ++rows_;
  if (buffer_.size() > (1u << 16)) {
    out_ << buffer_;
    buffer_.clear();
  }
}

fs::path TrajectoryWriter::Abandon() {
  out_ << buffer_;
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

std::vector<TrajectoryRow> ReadTrajectory(const fs::path& csv) {
  std::ifstream in(csv);
  if (!in) throw Error("cannot read " + csv.string());
  std::string line;
  std::getline(in, line);
  std::vector<TrajectoryRow> rows;
  while (std::getline(in, line)) {
    TrajectoryRow r;
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &r.t_s, &r.left_q,
                    &r.left_qdot, &r.left_torque, &r.right_q, &r.right_qdot, &r.right_torque,
                    &r.crank_theta, &r.crank_omega) != 9) {
      throw Error(fmt::format("{}: malformed row {}", csv.string(), rows.size() + 2));
    }
    rows.push_back(r);
  }
  return rows;
}

bool RunPlotScript(const PlotCommand& command) {
  const char* script_override = std::getenv("KNEECOSIM_PLOT_SCRIPT");
  const std::string script = script_override != nullptr ? script_override : KNEECOSIM_PLOT_SCRIPT;
  std::vector<std::string> argv_strings = {KNEECOSIM_PYTHON, script};
  argv_strings.insert(argv_strings.end(), command.arguments.begin(), command.arguments.end());
  std::vector<char*> argv;
  for (std::string& argument : argv_strings) argv.push_back(argument.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) {
    fmt::print(stderr, "kneecosim: plots skipped: cannot start {}: {}\n", argv[0],
               std::strerror(errno));
    return false;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    fmt::print(stderr, "kneecosim: plotting failed ({} {}); the run's data are complete\n", argv[0],
               script);
    return false;
  }
  return true;
}

}  // namespace kneecosim
