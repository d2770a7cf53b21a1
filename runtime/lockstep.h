#pragma once
/// @file
/// What a stepping loop hands out and takes, whatever the transport (rows, progress, restart
/// points, pacing), and co-simulation in one process: the orchestrator's loop
/// (runtime/orchestrator_loop.h) over the in-process bus (runtime/inprocess_bus.h), each
/// participant in the loop it runs in its own process over DDS, so both transports give the same
/// bits.

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "runtime/participant.h"
#include "runtime/trajectory.h"
#include "runtime/window_driver.h"

namespace kneecosim {

/// Where a run is, for progress lines.
struct Progress {
  std::int64_t steps_done = 0;  ///< complete trajectory rows - 1
  std::int64_t window = -1;     ///< the window being iterated (-1: none / monolithic)
  int iteration = 0;            ///< the newest iteration seen of it
};
/// Called now and then (every 256 steps or every window) while a run steps.
using ProgressCallback = std::function<void(const Progress& progress)>;

/// Wall time of the stepping loop only (set-up and output excluded), and the scheme's counts.
struct SteppingStats {
  std::int64_t steps = 0;
  double loop_wall_time_s = 0.0;
  SchemeStats scheme;           ///< empty for monolithic runs
  std::int64_t first_step = 0;  ///< a resumed run's loop took steps first_step .. steps only
  double StepsPerSecond() const {
    return loop_wall_time_s > 0 ? double(steps - first_step) / loop_wall_time_s : 0.0;
  }
};

/// At most `pace` simulated seconds per wall second (0: as fast as possible): how many steps may
/// be taken `elapsed_s` after stepping started.
/// Steps are granted in units of PaceGranularity (a window, at least 64 steps), so that a paced
/// run sends one grant per unit, not one per step.
std::int64_t PacedGrant(const Scenario& scenario, double pace, double elapsed_s);
std::int64_t PaceGranularity(const Scenario& scenario);
/// The wall time (s after stepping started) at which `steps` steps may have been taken.
double PacedWallTime(const Scenario& scenario, double pace, std::int64_t steps);
/// `start` + `seconds` as a time point, `seconds` capped at a year (a pace of 1e-300 would
/// overflow the clock's range: the wait is then one that only a stop ends).
std::chrono::steady_clock::time_point PacedDeadline(std::chrono::steady_clock::time_point start,
                                                    double seconds);

/// What a stepping loop hands out and may start from, whatever the transport.
struct StepIo {
  RowSink sink;                   ///< every trajectory row, in step order
  ProgressCallback progress;      ///< now and then
  CheckpointCallback checkpoint;  ///< at every restart point, after its row went to the sink
  /// Go on from here (rows 0 .. resume->point.step are written already); null: from t = 0.
  const RecorderCheckpoint* resume = nullptr;
  /// A paced run's wait for its next grant: returns at the deadline, or throws as soon as the
  /// run is to stop (a signal). Unset: a plain sleep (tests).
  std::function<void(std::chrono::steady_clock::time_point)> pace_wait;
};

/// Runs the participants for scenario.StepCount() steps; every row goes to `io.sink`.
/// `pace` as PacedGrant.
SteppingStats RunInProcessCosim(const Scenario& scenario,
                                std::vector<std::unique_ptr<Participant>> participants,
                                const StepIo& io, double pace = 0.0);
/// The same from t = 0 without checkpoints.
SteppingStats RunInProcessCosim(const Scenario& scenario,
                                std::vector<std::unique_ptr<Participant>> participants,
                                const RowSink& sink, const ProgressCallback& progress = {},
                                double pace = 0.0);

}  // namespace kneecosim
