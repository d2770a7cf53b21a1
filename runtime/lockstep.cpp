#include "runtime/lockstep.h"

#include <algorithm>
#include <cmath>

#include "runtime/inprocess_bus.h"
#include "runtime/orchestrator_loop.h"

namespace kneecosim {

std::int64_t PaceGranularity(const Scenario& scenario) {
  return std::max<std::int64_t>(scenario.WindowSteps(), 64);
}

std::int64_t PacedGrant(const Scenario& scenario, double pace, double elapsed_s) {
  if (pace <= 0.0) return scenario.StepCount();
  const std::int64_t granularity = PaceGranularity(scenario);
  const double steps = std::floor(elapsed_s * pace / scenario.cosim.step_s / granularity);
  return std::min(static_cast<std::int64_t>(steps) * granularity, scenario.StepCount());
}

double PacedWallTime(const Scenario& scenario, double pace, std::int64_t steps) {
  return static_cast<double>(steps) * scenario.cosim.step_s / pace;
}

std::chrono::steady_clock::time_point PacedDeadline(std::chrono::steady_clock::time_point start,
                                                    double seconds) {
  constexpr double kYear_s = 365.25 * 24 * 3600;
  return start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                     std::chrono::duration<double>(std::clamp(seconds, 0.0, kYear_s)));
}

SteppingStats RunInProcessCosim(const Scenario& scenario,
                                std::vector<std::unique_ptr<Participant>> participants,
                                const RowSink& sink, const ProgressCallback& progress,
                                double pace) {
  return RunInProcessCosim(scenario, std::move(participants),
                           StepIo{sink, progress, {}, nullptr, {}}, pace);
}

SteppingStats RunInProcessCosim(const Scenario& scenario,
                                std::vector<std::unique_ptr<Participant>> participants,
                                const StepIo& io, double pace) {
  InProcessBus bus(scenario, std::move(participants));
  OrchestratorRules rules;
  rules.pace = pace;
  return RunOrchestrator(scenario, bus, io, rules);
}

}  // namespace kneecosim
