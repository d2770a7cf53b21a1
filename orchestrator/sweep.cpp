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

bool RunSweep(const RunDescription& description, const fs::path& folder,
              const PointStepperFactory& make_stepper, int jobs) {
  const Sweep& sweep = *description.scenario.sweep;
  const std::string short_key = sweep.key.substr(sweep.key.find('.') + 1);
  const std::size_t count = sweep.values.size();
  // The overlay's plotting process, loading Python and matplotlib while the points step.
  std::unique_ptr<PlotServer> plot_server;
  if (description.make_plots) plot_server = std::make_unique<PlotServer>();

  std::vector<RunDescription> point_descriptions(count, description);
  std::vector<fs::path> point_folders(count);
  std::vector<Stepper> steppers(count);
  for (std::size_t i = 0; i < count; ++i) {
    RunDescription& point = point_descriptions[i];
    point.scenario = SweepPoint(description.scenario, i);
    point.quiet = true;
    point.show_progress = jobs <= 1;  // progress lines of concurrent points would garble
    point_folders[i] = folder / fmt::format("{}_{}", short_key, sweep.values[i]);
    fs::create_directory(point_folders[i]);
    steppers[i] = make_stepper(point.scenario, i);
  }

  // Up to `jobs` points at a time; each point owns its participants, solvers and output folder,
  // so the order in which they run cannot change a byte. Results are read in sweep order below.
  std::vector<RecordedRun> runs(count);
  std::mutex print_mutex;
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t i = next++; i < count; i = next++) {
      {
        std::lock_guard lock(print_mutex);
        fmt::print("[{}/{}] {} = {} -> {}\n", i + 1, count, sweep.key, sweep.values[i],
                   point_folders[i].string());
        std::fflush(stdout);
      }
      try {
        runs[i] = RecordRun(point_descriptions[i], point_folders[i], steppers[i]);
      } catch (const std::exception& error) {  // e.g. the folder cannot be written
        runs[i].error = error.what();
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

  std::vector<PeakVelocity> peaks;
  std::vector<std::string> plot_runs;
  bool all_completed = true;
  nlohmann::ordered_json points = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < count; ++i) {
    const RecordedRun& run = runs[i];
    points.push_back({{"value", sweep.values[i]},
                      {"folder", point_folders[i].filename().string()},
                      {"status", run.completed ? "completed" : "aborted"},
                      {"trajectory_sha256", run.trajectory_sha256}});
    if (!run.completed) {
      fmt::print(stderr, "kneecosim: sweep point {} = {} aborted: {}\n", sweep.key, sweep.values[i],
                 run.error);
      all_completed = false;
      continue;
    }
    PeakVelocity peak{sweep.values[i], 0.0, 0.0};
    for (const TrajectoryRow& row : ReadTrajectory(run.trajectory)) {
      peak.left_peak_qdot = std::max(peak.left_peak_qdot, std::fabs(row.left_qdot));
      peak.right_peak_qdot = std::max(peak.right_peak_qdot, std::fabs(row.right_qdot));
    }
    peaks.push_back(peak);
    plot_runs.push_back("--run");
    plot_runs.push_back(fmt::format("{}={}", sweep.values[i], run.trajectory.string()));
  }

  // The force-velocity table: printed, and saved next to the runs.
  const ForceVelocityVerdict verdict = CheckForceVelocity(peaks);
  std::ofstream table(folder / "force_velocity.csv");
  table << short_key << ",left_peak_abs_qdot,right_peak_abs_qdot\n";
  fmt::print("\npeak |q'| per point (rad/s)\n{:>8}  {:>14}  {:>14}\n", short_key, "left knee",
             "right knee");
  for (const PeakVelocity& p : peaks) {
    table << fmt::format("{:.17g},{:.17g},{:.17g}\n", p.value, p.left_peak_qdot, p.right_peak_qdot);
    fmt::print("{:>8}  {:>14.8f}  {:>14.8f}\n", p.value, p.left_peak_qdot, p.right_peak_qdot);
  }
  const auto say = [&](const char* knee, bool falls) {
    return fmt::format(
        "{} knee: peak |q'| {} as {} grows{}", knee,
        falls ? "falls monotonically" : "does NOT fall monotonically", short_key,
        falls ? " (the paper's claim holds)" : " (the paper's claim does not hold here)");
  };
  const std::string left_line = say("left", verdict.left_falls);
  const std::string right_line = say("right", verdict.right_falls);
  fmt::print("{}\n{}\n", left_line, right_line);

  nlohmann::ordered_json json;
  json["sweep"] = sweep.key;
  json["figure"] = sweep.figure;
  json["points"] = points;
  json["force_velocity"] = {{"left_falls_monotonically", verdict.left_falls},
                            {"right_falls_monotonically", verdict.right_falls},
                            {"left", left_line},
                            {"right", right_line}};
  json["status"] = all_completed ? "completed" : "aborted";

  if (description.make_plots && !plot_runs.empty()) {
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
                                  description.mode)};
    plot.arguments.insert(plot.arguments.end(), plot_runs.begin(), plot_runs.end());
    if (plot_server->Draw(plot)) {
      json["plots"] = {figure + "_overlay.png"};
      fmt::print("plot: {}\n", (folder / (figure + "_overlay.png")).string());
    }
  }
  WriteRunJson(folder, json);
  fmt::print("sweep record: {}\n", (folder / "run.json").string());
  return all_completed;
}

}  // namespace kneecosim
