#pragma once
/// @file
/// Co-simulation in one process: the three participants stepped in lockstep over an in-process
/// bus (a shared store matched by role and step). Jacobi macro steps: in step k every participant
/// reads only samples stamped <= k, so the order in which they are called does not matter.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "runtime/participant.h"
#include "runtime/trajectory.h"

namespace kneecosim {

/// Called now and then with the number of steps done.
using ProgressCallback = std::function<void(std::int64_t steps_done)>;

/// Wall time of the stepping loop only (set-up and output excluded).
struct SteppingStats {
  std::int64_t steps = 0;
  double loop_wall_time_s = 0.0;
  double StepsPerSecond() const { return loop_wall_time_s > 0 ? steps / loop_wall_time_s : 0.0; }
};

/// Runs the participants for scenario.StepCount() steps; every complete row goes to `sink`.
SteppingStats RunInProcessCosim(const Scenario& scenario,
                                std::vector<std::unique_ptr<Participant>> participants,
                                const RowSink& sink, const ProgressCallback& progress = {});

}  // namespace kneecosim
