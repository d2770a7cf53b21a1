#include "orchestrator/sweep.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>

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
              const std::function<Stepper(const Scenario&)>& make_stepper) {
  const Sweep& sweep = *description.scenario.sweep;
  const std::string short_key = sweep.key.substr(sweep.key.find('.') + 1);
  std::vector<PeakVelocity> peaks;
  std::vector<std::string> plot_runs;
  bool all_completed = true;
  nlohmann::ordered_json points = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < sweep.values.size(); ++i) {
    RunDescription point = description;
    point.scenario = SweepPoint(description.scenario, i);
    point.quiet = true;
    const fs::path point_folder = folder / fmt::format("{}_{}", short_key, sweep.values[i]);
    fs::create_directory(point_folder);
    fmt::print("[{}/{}] {} = {} -> {}\n", i + 1, sweep.values.size(), sweep.key, sweep.values[i],
               point_folder.string());
    const RecordedRun run = RecordRun(point, point_folder, make_stepper(point.scenario));
    points.push_back({{"value", sweep.values[i]},
                      {"folder", point_folder.filename().string()},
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
    if (RunPlotScript(plot)) {
      json["plots"] = {figure + "_overlay.png"};
      fmt::print("plot: {}\n", (folder / (figure + "_overlay.png")).string());
    }
  }
  WriteRunJson(folder, json);
  fmt::print("sweep record: {}\n", (folder / "run.json").string());
  return all_completed;
}

}  // namespace kneecosim
