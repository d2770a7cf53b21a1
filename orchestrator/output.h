#pragma once
/// @file
/// The output folder of a run: trajectory.csv, run.json and the plots. Nothing is ever written
/// over an earlier run: the folder is created exclusively, files are written under a temporary
/// name and renamed once complete, so a crash never leaves a truncated file looking complete.

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "runtime/trajectory.h"

namespace kneecosim {

/// Creates `requested` (which must not exist; ConfigError otherwise), or, if empty, a new
/// timestamped folder runs/<SafeFolderName(name)>-<UTC time> under the current directory.
/// `out_optional`: the command has a default folder (the refusal may say to leave --out away).
std::filesystem::path CreateOutputFolder(const std::filesystem::path& requested,
                                         const std::string& name, bool out_optional = true);

/// `text` (a scenario name: user text) as one harmless path component: letters, digits, '.',
/// '_' and '-' kept, anything else '_', no leading '.' or '-' (never "..", never a separator).
std::string SafeFolderName(const std::string& text);

/// Bytes of trajectory.csv per row, about (measured on the paper and pedaling scenarios: the
/// nine %.17g columns).
inline constexpr int kTrajectoryBytesPerRow = 168;

/// "1.2 GB", "340 MB".
std::string HumanBytes(double bytes);

/// Before a run: refuses (ConfigError naming `source`, the estimate and the free space) output of
/// `rows` trajectory rows that cannot fit where `requested` (or runs/ if empty) will be, and says
/// the estimate on stderr when it is over 1 GB.
void CheckOutputFits(const std::filesystem::path& requested, std::int64_t rows,
                     const std::string& source);

/// Writes trajectory.csv.partial row by row; Commit() renames it to trajectory.csv.
class TrajectoryWriter {
 public:
  explicit TrajectoryWriter(const std::filesystem::path& folder);
  /// Goes on with the folder's trajectory.csv.partial after its first `rows` rows, which end at
  /// byte `bytes` (what was written after them, a partial row included, is cut off). Throws
  /// Error if the file is missing or shorter.
  TrajectoryWriter(const std::filesystem::path& folder, std::int64_t rows, std::uint64_t bytes);
  void Write(const TrajectoryRow& row);
  /// Flushes and renames; returns the final path.
  std::filesystem::path Commit();
  /// Flushes what was written (kept as trajectory.csv.partial: an aborted run).
  std::filesystem::path Abandon();
  std::int64_t rows() const { return rows_; }
  /// Bytes of the file once everything written is flushed.
  std::uint64_t bytes() const { return flushed_ + buffer_.size(); }
  /// Writes out what is buffered (the rows are then in the file, for a checkpoint).
  void Flush();

 private:
  std::filesystem::path folder_;
  std::ofstream out_;
  std::string buffer_;
  std::int64_t rows_ = 0;
  std::uint64_t flushed_ = 0;
};

/// Writes `json` to folder/run.json via a temporary file and rename.
void WriteRunJson(const std::filesystem::path& folder, const nlohmann::ordered_json& json);

/// Reads a trajectory.csv written by TrajectoryWriter.
std::vector<TrajectoryRow> ReadTrajectory(const std::filesystem::path& csv);
/// The same, a row at a time (an hour's file is over 600 MB): on_row(row index, row).
void ForEachTrajectoryRow(const std::filesystem::path& csv,
                          const std::function<void(std::size_t, const TrajectoryRow&)>& on_row);

/// The interpreter and script that draw the plots (Debian python3 + matplotlib).
struct PlotCommand {
  std::vector<std::string> arguments;  ///< after `python3 kneecosim_plot.py`
  /// RunPlotScript kills the script after this long (an animation of a long run takes minutes).
  std::chrono::seconds timeout{600};
};

/// DrawTrajectoryPlot kills kneecosim-plot after this long (it takes about 0.3 s).
inline constexpr std::chrono::seconds kTrajectoryPlotTimeout{60};
/// Draws a run's trajectory.png (the paper's Fig. 6 layout, the crank too if `crank`) with
/// kneecosim-plot (PLplot, no Python start: orchestrator/trajectory_plot_main.cpp); returns false
/// (after printing why) if it failed.
bool DrawTrajectoryPlot(const std::filesystem::path& csv, const std::filesystem::path& png,
                        const std::string& title, bool crank);

/// Runs the plot script once; returns false (after printing why) if it failed: a plot is never
/// worth losing a run for.
bool RunPlotScript(const PlotCommand& command);

/// One plotting process (`python3 kneecosim_plot.py serve --fd 3`) for every figure of a run or
/// a sweep. It is started before the stepping, so Python and matplotlib load while the run steps;
/// Draw() sends one command (a JSON array of arguments, one line, over a socket) and waits for
/// its answer. Thread-safe: draws are serialised.
class PlotServer {
 public:
  /// How long one figure may take before the plotting process is killed.
  static constexpr int kDrawTimeoutMs = 120'000;

  /// Starts the process; if that fails, every Draw() returns false (the reason said once).
  PlotServer();
  /// Closes the socket and ends and reaps the process (every answered figure is complete).
  ~PlotServer();
  PlotServer(const PlotServer&) = delete;
  PlotServer& operator=(const PlotServer&) = delete;

  /// Draws one figure; false (after printing why) if it failed.
  bool Draw(const PlotCommand& command);

 private:
  void Stop();

  std::mutex mutex_;
  pid_t pid_ = -1;
  int socket_ = -1;
  std::string received_;
};

/// Host name of this machine.
std::string HostName();

/// UTC time as 2026-12-13T12:00:00Z.
std::string UtcTimestamp();

}  // namespace kneecosim
