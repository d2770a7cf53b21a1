// `kneecosim scenarios` and `kneecosim compare` (app/scenarios_command.h).

#include "app/scenarios_command.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "config/scenario_loader.h"
#include "model/errors.h"
#include "orchestrator/output.h"

#ifndef KNEECOSIM_SCENARIOS_DIR
#error "KNEECOSIM_SCENARIOS_DIR must name the shipped scenarios/ folder (app/CMakeLists.txt)"
#endif

namespace kneecosim {

namespace fs = std::filesystem;

fs::path ShippedScenariosFolder() { return KNEECOSIM_SCENARIOS_DIR; }

namespace {

/// The keys a user picks a scenario by: duration, step and scheme; the model; the crank; a sweep.
std::string MainKeys(const Scenario& s) {
  std::string keys = fmt::format("cosim.t_end = {:g} s, cosim.step = {:g} s, cosim.scheme = {}",
                                 s.cosim.t_end_s, s.cosim.step_s, CosimSchemeName(s.cosim.scheme));
  keys += fmt::format("\n  model.x = {:g}, J = {:g}, a = {:g}, b = {:g}, c = {:g}, c_right = {:g}",
                      s.drive.muscle_length_change_cm, s.knee.inertia, s.knee.damping,
                      s.knee.cubic_stiffness, s.left_drive_gain, s.right_drive_gain);
  const model::CrankParams& c = s.crank;
  if (c.cleat_stiffness == 0.0 && c.cleat_damping == 0.0) {
    keys += "\n  crank: legs free (k = d = 0, the paper's equations)";
  } else {
    keys += fmt::format(
        "\n  crank: k = {:g}, d = {:g}, I = {:g}, d_c = {:g}, {} map, {:g} rpm at t = 0",
        c.cleat_stiffness, c.cleat_damping, c.inertia, c.damping,
        c.kinematics == model::Kinematics::kPlanar ? "planar" : "cosine",
        s.initial.crank_omega_rad_s * 60.0 / (2.0 * M_PI));
  }
  if (s.sweep) {
    keys += fmt::format("\n  sweep {} = {}", s.sweep->key, fmt::join(s.sweep->values, ", "));
  }
  return keys;
}

}  // namespace

int RunScenariosCommand(const fs::path& dir) {
  std::error_code error;
  if (!fs::is_directory(dir, error)) {
    throw ConfigError(
        fmt::format("scenarios {}: not a folder; expected a folder of scenario "
                    "TOML files (default: {})",
                    dir.string(), ShippedScenariosFolder().string()));
  }
  std::vector<fs::path> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir, error)) {
    if (entry.path().extension() == ".toml") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    throw ConfigError(
        fmt::format("scenarios {}: no .toml file in it; expected a folder of "
                    "scenario files (default: {})",
                    dir.string(), ShippedScenariosFolder().string()));
  }
  fmt::print("Scenarios in {} (kneecosim run FILE; every key: docs/running.md):\n\n", dir.string());
  for (const fs::path& file : files) {
    try {
      const Scenario scenario = LoadScenario(file);
      const std::string description = ScenarioDescription(file);
      fmt::print("{}\n  {}{}\n  {}\n", file.filename().string(), scenario.name,
                 description.empty() ? "" : ": " + description, MainKeys(scenario));
    } catch (const ConfigError& bad) {
      fmt::print("{}\n  not a valid scenario: {}\n", file.filename().string(), bad.what());
    }
  }
  return 0;
}

namespace {

struct Column {
  const char* name;
  double TrajectoryRow::*member;
};
constexpr std::array<Column, 8> kColumns = {{
    {"left_q", &TrajectoryRow::left_q},
    {"left_qdot", &TrajectoryRow::left_qdot},
    {"left_torque", &TrajectoryRow::left_torque},
    {"right_q", &TrajectoryRow::right_q},
    {"right_qdot", &TrajectoryRow::right_qdot},
    {"right_torque", &TrajectoryRow::right_torque},
    {"crank_theta", &TrajectoryRow::crank_theta},
    {"crank_omega", &TrajectoryRow::crank_omega},
}};

/// A run folder's trajectory.csv, or the CSV file itself; ConfigError naming what is wrong.
fs::path TrajectoryOf(const fs::path& run, const char* which) {
  std::error_code error;
  if (fs::is_directory(run, error)) {
    const fs::path csv = run / "trajectory.csv";
    if (fs::is_regular_file(csv, error)) return csv;
    throw ConfigError(fmt::format(
        "compare {} {}: no trajectory.csv in it{}; expected a run folder of `kneecosim run` "
        "or a trajectory CSV file",
        which, run.string(),
        fs::exists(run / "trajectory.csv.partial", error)
            ? " (the run was aborted: compare its trajectory.csv.partial by name)"
            : ""));
  }
  if (fs::is_regular_file(run, error)) return run;
  throw ConfigError(
      fmt::format("compare {} {}: no such folder or file; expected a run folder of "
                  "`kneecosim run` or a trajectory CSV file",
                  which, run.string()));
}

std::vector<TrajectoryRow> Read(const fs::path& csv, const char* which) {
  try {
    return ReadTrajectory(csv);
  } catch (const std::exception& error) {
    throw ConfigError(fmt::format("compare {} {}: {}", which, csv.string(), error.what()));
  }
}

/// "10001 rows, t = 0 to 10 s, h = 0.001 s".
std::string Grid(const std::vector<TrajectoryRow>& rows) {
  if (rows.empty()) return "no rows";
  const double h = rows.size() > 1 ? rows[1].t_s - rows[0].t_s : 0.0;
  return fmt::format("{} rows, t = {:g} to {:g} s, h = {:g} s", rows.size(), rows.front().t_s,
                     rows.back().t_s, h);
}

}  // namespace

int RunCompareCommand(const CompareOptions& options) {
  const fs::path a_csv = TrajectoryOf(options.a, "RUN_A");
  const fs::path b_csv = TrajectoryOf(options.b, "RUN_B");
  std::error_code error;
  if (!options.plot.empty()) {
    if (fs::exists(options.plot, error)) {
      throw ConfigError(fmt::format(
          "--plot {}: the file exists already; kneecosim never writes over it: choose another",
          options.plot.string()));
    }
    if (options.plot.extension() != ".png") {
      throw ConfigError(
          fmt::format("--plot {}: expected a file name ending in .png", options.plot.string()));
    }
    const fs::path folder = options.plot.has_parent_path() ? options.plot.parent_path() : ".";
    if (!fs::is_directory(folder, error)) {
      throw ConfigError(fmt::format("--plot {}: no folder {} to write it in", options.plot.string(),
                                    folder.string()));
    }
  }
  const std::vector<TrajectoryRow> a = Read(a_csv, "RUN_A");
  const std::vector<TrajectoryRow> b = Read(b_csv, "RUN_B");
  bool same_grid = a.size() == b.size() && !a.empty();
  for (std::size_t i = 0; same_grid && i < a.size(); ++i) same_grid = a[i].t_s == b[i].t_s;
  if (!same_grid) {
    throw ConfigError(fmt::format(
        "compare: the runs are on different time grids (RUN_A {}: {}; RUN_B {}: {}); expected "
        "two runs with the same cosim.step and cosim.t_end",
        a_csv.string(), Grid(a), b_csv.string(), Grid(b)));
  }
  fmt::print("compare {}\n   with {}\n({})\n\n", a_csv.string(), b_csv.string(), Grid(a));
  fmt::print("{:<13} {:>12} {:>10} {:>22} {:>22}\n", "column", "max |A - B|", "at t (s)", "A there",
             "B there");
  double largest = -1.0;
  std::string largest_column;
  double largest_t = 0.0;
  for (const Column& column : kColumns) {
    double worst = -1.0;
    std::size_t at = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const double difference = std::fabs(a[i].*column.member - b[i].*column.member);
      // A NaN in one run and not the other counts as the largest difference there is.
      const double counted = std::isnan(difference) ? HUGE_VAL : difference;
      if (counted > worst) {
        worst = counted;
        at = i;
      }
    }
    const double shown = std::fabs(a[at].*column.member - b[at].*column.member);
    fmt::print("{:<13} {:>12.3e} {:>10.4f} {:>22.17g} {:>22.17g}\n", column.name, shown, a[at].t_s,
               a[at].*column.member, b[at].*column.member);
    if (worst > largest) {
      largest = worst;
      largest_column = column.name;
      largest_t = a[at].t_s;
    }
  }
  if (largest == 0.0) {
    fmt::print("\nidentical in every column\n");
  } else {
    fmt::print("\nlargest difference: {} {:.3e} at t = {:g} s\n", largest_column, largest,
               largest_t);
  }
  if (!options.plot.empty()) {
    PlotCommand command;
    command.arguments = {
        "compare",
        "--a",
        a_csv.string(),
        "--b",
        b_csv.string(),
        "--out",
        options.plot.string(),
        "--title",
        fmt::format("{} - {}", options.a.filename().string(), options.b.filename().string())};
    if (!RunPlotScript(command)) return 1;
    fmt::print("plot: {}\n", options.plot.string());
  }
  return 0;
}

}  // namespace kneecosim
