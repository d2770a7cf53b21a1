#pragma once
/// @file
/// Records one run into its output folder, whatever does the stepping (in-process lockstep,
/// monolithic solve, or the DDS orchestrator): trajectory.csv, run.json, plots.

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "orchestrator/checkpoint_file.h"
#include "orchestrator/output.h"
#include "orchestrator/run_kind.h"
#include "runtime/lockstep.h"
#include "runtime/scenario.h"

namespace kneecosim {

/// What run.json says about the run besides its results.
struct RunDescription {
  Scenario scenario;
  std::filesystem::path scenario_file;
  std::vector<std::string> overrides;  ///< the --set assignments given, as typed
  RunMode mode = RunMode::kCosim;
  RunTransport transport = RunTransport::kInProcess;
  std::string run_id;
  bool make_plots = true;
  bool quiet = false;         ///< no summary on stdout
  bool paths_only = false;    ///< `run --quiet`: of the summary, only the paths of the outputs
  bool show_progress = true;  ///< the progress line on stderr (on a terminal)
  std::string build_id;       ///< this build's (kept in the checkpoint)
  /// The checkpoint file is rewritten at most this often (s; 0: at every restart point).
  double checkpoint_interval_s = 1.0;
  /// What `kneecosim resume` needs of a DDS run (domain, transport, ...).
  nlohmann::ordered_json dds = nlohmann::ordered_json::object();
  /// Going on from this checkpoint of the folder (kneecosim resume); null: a new run.
  const CheckpointFile* resume = nullptr;
};

/// Does the stepping: sends every row to io.sink (a row sent twice, after a rollback, is written
/// once), reports progress and restart points, goes on from io.resume if set, and fills
/// `participants` (a JSON array of {role, host, pid}) and `extra` (transport-specific fields for
/// run.json; "restarts" is copied into every checkpoint).
using Stepper = std::function<SteppingStats(const StepIo& io, nlohmann::ordered_json& participants,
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
/// The tight reference (RunReference, runtime/monolithic.h), in this process.
Stepper ReferenceStepper(const Scenario& scenario);

}  // namespace kneecosim
