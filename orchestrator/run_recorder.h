#pragma once
/// @file
/// Records one run into its output folder, whatever does the stepping (in-process lockstep,
/// monolithic solve, or the DDS orchestrator): trajectory.csv, run.json, plots.

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "orchestrator/output.h"
#include "runtime/lockstep.h"
#include "runtime/scenario.h"

namespace kneecosim {

/// What run.json says about the run besides its results.
struct RunDescription {
  Scenario scenario;
  std::filesystem::path scenario_file;
  std::vector<std::string> overrides;  ///< the --set assignments given, as typed
  std::string mode = "cosim";          ///< cosim | monolithic
  std::string transport = "inproc";    ///< inproc | dds
  std::string run_id;
  bool make_plots = true;
  bool quiet = false;         ///< no summary on stdout
  bool show_progress = true;  ///< the progress line on stderr (on a terminal)
};

/// Does the stepping: sends every row to the sink, reports progress, and fills `participants`
/// (a JSON array of {role, host, pid}) and `extra` (transport-specific fields for run.json).
using Stepper = std::function<SteppingStats(const RowSink& sink, const ProgressCallback& progress,
                                            nlohmann::ordered_json& participants,
                                            nlohmann::ordered_json& extra)>;

/// Result of a recorded run.
struct RecordedRun {
  bool completed = false;
  std::string error;
  std::filesystem::path trajectory;
  std::string trajectory_sha256;
  SteppingStats stats;
};

/// Runs `stepper` writing into `folder` (already created). Never throws for a failed run: the
/// partial trajectory and run.json with "status": "aborted" and the reason are kept.
RecordedRun RecordRun(const RunDescription& description, const std::filesystem::path& folder,
                      const Stepper& stepper);

/// Stepper for --transport inproc --mode cosim; `pace` as RunInProcessCosim's.
Stepper InProcessStepper(const Scenario& scenario, double pace = 0.0);
/// Stepper for --mode monolithic.
Stepper MonolithicStepper(const Scenario& scenario);

}  // namespace kneecosim
