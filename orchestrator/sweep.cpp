#include "orchestrator/sweep.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <mutex>
#include <thread>

#include "config/scenario_loader.h"
#include "orchestrator/output.h"
#include "process/signals.h"

namespace kneecosim {

namespace fs = std::filesystem;

ForceVelocityVerdict CheckForceVelocity(const std::vector<PeakVelocity>& points) {
  ForceVelocityVerdict verdict{true, true};
  for (std::size_t i = 1; i < points.size(); ++i) {
    verdict.left_falls =
        verdict.left_falls && points[i].left_peak_qdot < points[i - 1].left_peak_qdot;
    verdict.right_falls =
        verdict.right_falls && points[i].right_peak_qdot < points[i - 1].right_peak_qdot;
  }
  return verdict;
}

namespace {

/// The keys the paper makes its force-velocity claim about (Figs. 7-8).
bool PaperClaimsAbout(const std::string& key) { return key == "model.J" || key == "model.a"; }

/// What was measured for one knee, and the paper's verdict where it has one and the run can
/// judge it: a peak must lie inside every point's run (else the value is an end value, |q'|
/// still growing at t_end).
std::string SayVerdict(const char* knee, bool falls, const std::string& short_key,
                       const std::string& key, const std::vector<std::string>& no_peak,
                       double t_end_s, std::string& paper_claim) {
  if (!no_peak.empty()) {
    std::string values;
    for (const std::string& value : no_peak) values += (values.empty() ? "" : ", ") + value;
    paper_claim = "cannot be judged";
    return fmt::format(
        "{} knee: no peak of |q'| within t_end = {} s for {} = {} (|q'| still growing at the "
        "end): the table holds end values, not peaks; run longer to compare peaks{}",
        knee, t_end_s, short_key, values,
        PaperClaimsAbout(key) ? " (the paper's claim cannot be judged from this run)" : "");
  }
  const std::string measured =
      fmt::format("{} knee: peak |q'| {} as {} grows", knee,
                  falls ? "falls monotonically" : "does NOT fall monotonically", short_key);
  if (!PaperClaimsAbout(key)) {
    paper_claim = "none (the paper claims nothing about " + key + ")";
    return measured;
  }
  paper_claim = falls ? "holds" : "does not hold";
  return measured +
         (falls ? " (the paper's claim holds)" : " (the paper's claim does not hold here)");
}

/// The points of a sweep: each its description, folder and stepper.
struct SweepPoints {
  std::vector<RunDescription> descriptions;
  std::vector<fs::path> folders;
  std::vector<Stepper> steppers;
};

SweepPoints PlanPoints(const RunDescription& description, const fs::path& folder,
                       const PointStepperFactory& make_stepper, int jobs) {
  const Sweep& sweep = *description.scenario.sweep;
  const std::string short_key = sweep.key.substr(sweep.key.find('.') + 1);
  const std::size_t count = sweep.values.size();
  SweepPoints points{std::vector<RunDescription>(count, description), std::vector<fs::path>(count),
                     std::vector<Stepper>(count)};
  for (std::size_t i = 0; i < count; ++i) {
    RunDescription& point = points.descriptions[i];
    point.scenario = SweepPoint(description.scenario, i);
    point.quiet = true;
    point.paths_only = false;
    // Progress lines of concurrent points would garble.
    point.show_progress = jobs <= 1 && !description.paths_only;
    points.folders[i] =
        folder / fmt::format("{}_{}", short_key, fmt::format("{}", sweep.values[i]));
    points.steppers[i] = make_stepper(point.scenario, i);
  }
  return points;
}

/// What became of each point.
struct PointRuns {
  std::vector<RecordedRun> runs;
  std::vector<char> not_run;  ///< interrupted before the point started
};

/// Records up to `jobs` points at a time; each point owns its participants, solvers and output
/// folder, so the order in which they run cannot change a byte. Results are in sweep order.
PointRuns RecordPoints(const RunDescription& description, const SweepPoints& points, int jobs) {
  const Sweep& sweep = *description.scenario.sweep;
  const std::size_t count = sweep.values.size();
  PointRuns result{std::vector<RecordedRun>(count), std::vector<char>(count, 0)};
  std::mutex print_mutex;
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t i = next++; i < count; i = next++) {
      if (StopSignalReceived() != 0) {
        result.not_run[i] = 1;
        continue;
      }
      fs::create_directory(points.folders[i]);
      if (!description.paths_only) {
        std::lock_guard lock(print_mutex);
        fmt::print("[{}/{}] {} = {} -> {}\n", i + 1, count, sweep.key, sweep.values[i],
                   points.folders[i].string());
        std::fflush(stdout);  // a pipe (| tee) sees each point as it starts
      }
      try {
        result.runs[i] = RecordRun(points.descriptions[i], points.folders[i], points.steppers[i]);
      } catch (const std::exception& error) {  // e.g. the folder cannot be written
        result.runs[i].error = error.what();
      }
    }
  };
  const std::size_t threads = std::min<std::size_t>(std::max(jobs, 1), count);
  if (threads <= 1) {
    work();
  } else {
    std::vector<std::jthread> workers;
    for (std::size_t t = 0; t < threads; ++t) workers.emplace_back(work);
  }
  return result;
}

/// The peak |q'| of each knee in a trajectory, and whether it is the last row (no peak within
/// the run: |q'| still growing at t_end).
struct PointPeak {
  PeakVelocity peak;
  bool left_at_end = false, right_at_end = false;
};

PointPeak PeakOf(double value, const fs::path& trajectory) {
  PointPeak result{{value, 0.0, 0.0}};
  const std::vector<TrajectoryRow> rows = ReadTrajectory(trajectory);
  std::size_t left_at = 0, right_at = 0;
  for (std::size_t r = 0; r < rows.size(); ++r) {
    if (std::fabs(rows[r].left_qdot) > result.peak.left_peak_qdot) {
      result.peak.left_peak_qdot = std::fabs(rows[r].left_qdot);
      left_at = r;
    }
    if (std::fabs(rows[r].right_qdot) > result.peak.right_peak_qdot) {
      result.peak.right_peak_qdot = std::fabs(rows[r].right_qdot);
      right_at = r;
    }
  }
  result.left_at_end = !rows.empty() && left_at + 1 == rows.size();
  result.right_at_end = !rows.empty() && right_at + 1 == rows.size();
  return result;
}

/// The force-velocity table: force_velocity.csv next to the runs, and on stdout if `say`.
void WriteForceVelocityTable(const fs::path& folder, const std::string& short_key,
                             const std::vector<PeakVelocity>& peaks, bool say) {
  std::ofstream table(folder / "force_velocity.csv");
  table << short_key << ",left_peak_abs_qdot,right_peak_abs_qdot\n";
  if (say) {
    fmt::print("\npeak |q'| per point (rad/s)\n{:>8}  {:>14}  {:>14}\n", short_key, "left knee",
               "right knee");
  }
  for (const PeakVelocity& p : peaks) {
    table << fmt::format("{:.17g},{:.17g},{:.17g}\n", p.value, p.left_peak_qdot, p.right_peak_qdot);
    if (say) {
      fmt::print("{:>8}  {:>14.8f}  {:>14.8f}\n", p.value, p.left_peak_qdot, p.right_peak_qdot);
    }
  }
}

/// The overlay plot of the completed points (`plot_runs`: "--run VALUE=FILE" pairs), named in
/// the sweep's run.json.
void DrawOverlay(const RunDescription& description, const fs::path& folder,
                 const std::vector<std::string>& plot_runs, PlotServer& plot_server,
                 nlohmann::ordered_json& json) {
  const Sweep& sweep = *description.scenario.sweep;
  const std::string short_key = sweep.key.substr(sweep.key.find('.') + 1);
  PlotCommand plot;
  const std::string figure = sweep.figure.empty() ? "fig7" : sweep.figure;
  plot.arguments = {"sweep",
                    "--out",
                    (folder / (figure + "_overlay.png")).string(),
                    "--figure",
                    figure,
                    "--key",
                    short_key,
                    "--title",
                    fmt::format("{}: sweep of {} ({})", description.scenario.name, sweep.key,
                                RunModeName(description.mode))};
  plot.arguments.insert(plot.arguments.end(), plot_runs.begin(), plot_runs.end());
  if (plot_server.Draw(plot)) {
    json["plots"] = {figure + "_overlay.png"};
    fmt::print("plot: {}\n", (folder / (figure + "_overlay.png")).string());
  }
}

}  // namespace

bool RunSweep(const RunDescription& description, const fs::path& folder,
              const PointStepperFactory& make_stepper, int jobs) {
  const Sweep& sweep = *description.scenario.sweep;
  const std::string short_key = sweep.key.substr(sweep.key.find('.') + 1);
  const std::size_t count = sweep.values.size();
  // The overlay's plotting process, loading Python and matplotlib while the points step.
  std::unique_ptr<PlotServer> plot_server;
  if (description.make_plots) plot_server = std::make_unique<PlotServer>();
  const SweepPoints planned = PlanPoints(description, folder, make_stepper, jobs);
  const PointRuns recorded = RecordPoints(description, planned, jobs);

  std::vector<PeakVelocity> peaks;
  std::vector<std::string> left_no_peak, right_no_peak;
  std::vector<std::string> plot_runs;
  bool all_completed = true;
  std::string stopped;
  nlohmann::ordered_json points = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < count; ++i) {
    const std::string value_text = fmt::format("{}", sweep.values[i]);
    if (recorded.not_run[i] != 0) {
      // Interrupted: the points not run yet are listed as such, and the sweep ends.
      points.push_back({{"value", sweep.values[i]}, {"status", "not run"}});
      continue;
    }
    const RecordedRun& run = recorded.runs[i];
    points.push_back({{"value", sweep.values[i]},
                      {"folder", planned.folders[i].filename().string()},
                      {"status", run.completed ? "completed" : "aborted"},
                      {"trajectory_sha256", run.trajectory_sha256}});
    if (!run.completed) {
      fmt::print(stderr, "kneecosim: sweep point {} = {} aborted: {}\n", sweep.key, value_text,
                 run.error);
      all_completed = false;
      if (StopSignalReceived() != 0) stopped = run.error;
      continue;
    }
    const PointPeak peak = PeakOf(sweep.values[i], run.trajectory);
    if (peak.left_at_end) left_no_peak.push_back(value_text);
    if (peak.right_at_end) right_no_peak.push_back(value_text);
    peaks.push_back(peak.peak);
    plot_runs.push_back("--run");
    plot_runs.push_back(fmt::format("{}={}", sweep.values[i], run.trajectory.string()));
  }

  const bool say = !description.paths_only;
  WriteForceVelocityTable(folder, short_key, peaks, say);
  const ForceVelocityVerdict verdict = CheckForceVelocity(peaks);
  const double t_end_s = description.scenario.cosim.t_end_s;
  std::string left_claim, right_claim;
  const std::string left_line = SayVerdict("left", verdict.left_falls, short_key, sweep.key,
                                           left_no_peak, t_end_s, left_claim);
  const std::string right_line = SayVerdict("right", verdict.right_falls, short_key, sweep.key,
                                            right_no_peak, t_end_s, right_claim);
  if (say) fmt::print("{}\n{}\n", left_line, right_line);

  nlohmann::ordered_json json;
  json["sweep"] = sweep.key;
  json["figure"] = sweep.figure;
  json["scenario_file"] = description.scenario_file.string();
  json["overrides"] = description.overrides;
  json["points"] = points;
  json["force_velocity"] = {{"left_falls_monotonically", verdict.left_falls},
                            {"right_falls_monotonically", verdict.right_falls},
                            {"left_peak_within_run", left_no_peak.empty()},
                            {"right_peak_within_run", right_no_peak.empty()},
                            {"left_paper_claim", left_claim},
                            {"right_paper_claim", right_claim},
                            {"left", left_line},
                            {"right", right_line}};
  json["status"] = all_completed ? "completed" : "aborted";
  if (!stopped.empty()) json["reason"] = stopped;
  if (description.make_plots && !plot_runs.empty()) {
    DrawOverlay(description, folder, plot_runs, *plot_server, json);
  }
  WriteRunJson(folder, json);
  fmt::print("sweep record: {}\n", (folder / "run.json").string());
  return all_completed;
}

}  // namespace kneecosim
