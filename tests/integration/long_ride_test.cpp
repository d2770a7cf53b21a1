// A long ride (ctest label `long`): pedaling for 1000 s, on both pedal maps, completes with the
// defaults. On main before the window integrator was frozen, window 2906 (t = 290.6 s) stalled
// at its integrator's noise and the run aborted.

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "config/scenario_loader.h"
#include "orchestrator/participants.h"
#include "runtime/lockstep.h"

namespace kneecosim {
namespace {

TEST(LongRide, PedalingFor1000SecondsCompletesOnBothMaps) {
  for (const char* kinematics : {"cosine", "planar"}) {
    const Scenario s =
        LoadScenario(std::string(KNEECOSIM_SOURCE_DIR) + "/scenarios/pedaling.toml",
                     {"cosim.t_end=1000", std::string("crank.kinematics=") + kinematics});
    std::int64_t rows = 0;
    bool finite = true;
    const SteppingStats stats =
        RunInProcessCosim(s, MakeParticipants(s), [&](std::int64_t step, const TrajectoryRow& r) {
          EXPECT_EQ(step, rows);
          ++rows;
          finite = finite && std::isfinite(r.crank_theta) && std::isfinite(r.left_q);
        });
    fmt::print(
        "pedaling ({}), t_end 1000: {} rows, {:.2f} iterations per window (max {}), "
        "{:.0f} steps/s\n",
        kinematics, rows, stats.scheme.MeanIterations(), stats.scheme.max_iterations,
        stats.StepsPerSecond());
    EXPECT_EQ(rows, 1000001);
    EXPECT_TRUE(finite);
    EXPECT_EQ(stats.scheme.windows, 10000);
    EXPECT_LE(stats.scheme.max_residual_accepted, 1e-10);
  }
}

}  // namespace
}  // namespace kneecosim
