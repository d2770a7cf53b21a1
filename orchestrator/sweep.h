#pragma once
/// @file
/// Parameter sweeps (paper Figs. 6-8): one recorded run per value, an overlay plot, and for every
/// sweep the table of peak |q'| per point and knee with the verdict on the paper's force-velocity
/// claim ("angular velocity falls as J or a grows").

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "orchestrator/run_recorder.h"

namespace kneecosim {

/// Peak |q'| of both knees for one sweep point.
struct PeakVelocity {
  double value;
  double left_peak_qdot;
  double right_peak_qdot;
};

/// Verdict of the force-velocity check: true if peak |q'| strictly falls with every step of the
/// swept value, for that knee.
struct ForceVelocityVerdict {
  bool left_falls;
  bool right_falls;
};
ForceVelocityVerdict CheckForceVelocity(const std::vector<PeakVelocity>& points);

/// Makes the Stepper of sweep point `point_index` (0-based, in the order of sweep.values).
using PointStepperFactory = std::function<Stepper(const Scenario& point, std::size_t point_index)>;

/// Runs every point of `sweep` (scenario.sweep set) into folder/<key>_<value>, then the overlay
/// plot and the force-velocity table (force_velocity.csv, printed). Up to `jobs` points run at
/// the same time, each in its own thread with its own participants (no state is shared between
/// points), so every output is byte-identical to a serial sweep (jobs = 1). Returns false if a
/// point failed.
bool RunSweep(const RunDescription& description, const std::filesystem::path& folder,
              const PointStepperFactory& make_stepper, int jobs);

}  // namespace kneecosim
