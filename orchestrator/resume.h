#pragma once
/// @file
/// `kneecosim resume RUN_DIR` (docs/faults.md): a run whose processes all died (the
/// orchestrator killed, Ctrl-C, a power cut) goes on from its folder's checkpoint, in-process or
/// over DDS as it ran, to the bytes of a run that never stopped.

#include <filesystem>
#include <string>

#include "orchestrator/checkpoint_file.h"
#include "runtime/scenario.h"

namespace kneecosim {

/// Throws ConfigError (one line naming the file, key and value) unless `checkpoint` was written
/// by this build for `scenario` (the run's scenario file with its overrides, loaded again now).
void CheckResumable(const CheckpointFile& checkpoint, const Scenario& scenario,
                    const std::filesystem::path& folder);

/// What `kneecosim resume` may change of the run it resumes.
struct ResumeOptions {
  std::filesystem::path folder;
  int domain = -1;  ///< -1: the run's own
  bool no_plots = false;
  double checkpoint_interval_s = 1.0;
  int restarts = 3;
  double rejoin_timeout_s = 10.0;
  double join_timeout_s = 10.0;
  double pace = 0.0;
};

/// Resumes the run in `options.folder`; returns the exit status (0 completed, 1 run failure).
/// Throws ConfigError (exit 2, nothing written) for a folder that cannot be resumed: a completed
/// run, no checkpoint, another build, a scenario that changed.
int ResumeRun(const ResumeOptions& options);

}  // namespace kneecosim
