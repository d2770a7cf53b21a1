// In-process co-simulation against the monolithic reference: agreement on the paper scenario,
// first-order convergence on the pedaling scenario, and bitwise determinism.

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "config/scenario_loader.h"
#include "orchestrator/participants.h"
#include "orchestrator/sweep.h"
#include "runtime/lockstep.h"
#include "runtime/monolithic.h"

namespace kneecosim {
namespace {

std::string ScenarioPath(const char* name) {
  return std::string(KNEECOSIM_SOURCE_DIR) + "/scenarios/" + name;
}

std::vector<TrajectoryRow> Cosim(const Scenario& s) {
  std::vector<TrajectoryRow> rows;
  RunInProcessCosim(s, MakeParticipants(s),
                    [&](std::int64_t, const TrajectoryRow& r) { rows.push_back(r); });
  return rows;
}

std::vector<TrajectoryRow> Monolithic(const Scenario& s) {
  std::vector<TrajectoryRow> rows;
  RunMonolithic(s, [&](std::int64_t, const TrajectoryRow& r) { rows.push_back(r); });
  return rows;
}

std::vector<double> Columns(const TrajectoryRow& r) {
  return {r.t_s,        r.left_q,       r.left_qdot,   r.left_torque, r.right_q,
          r.right_qdot, r.right_torque, r.crank_theta, r.crank_omega};
}

/// Largest difference per column over rows of the same times (b may be on a finer grid).
std::vector<double> MaxColumnError(const std::vector<TrajectoryRow>& a,
                                   const std::vector<TrajectoryRow>& b, std::size_t b_stride = 1) {
  EXPECT_EQ((a.size() - 1) * b_stride + 1, b.size());
  std::vector<double> error(9, 0.0);
  for (std::size_t i = 0; i < a.size() && i * b_stride < b.size(); ++i) {
    const auto x = Columns(a[i]);
    const auto y = Columns(b[i * b_stride]);
    for (std::size_t j = 0; j < 9; ++j) error[j] = std::max(error[j], std::fabs(x[j] - y[j]));
  }
  return error;
}

TEST(PaperScenario, CosimAgreesWithMonolithicInEveryColumn) {
  const Scenario s = LoadScenario(ScenarioPath("paper.toml"));
  const auto cosim = Cosim(s);
  const auto mono = Monolithic(s);
  ASSERT_EQ(cosim.size(), 10001u);
  const auto error = MaxColumnError(cosim, mono);
  const char* names[] = {"t",          "left_q",       "left_qdot",   "left_torque", "right_q",
                         "right_qdot", "right_torque", "crank_theta", "crank_omega"};
  for (std::size_t j = 0; j < 9; ++j) {
    fmt::print("paper cosim vs monolithic {:>13}: {:.3e}\n", names[j], error[j]);
    EXPECT_LE(error[j], 1e-7) << names[j];
  }
  // The knees really moved: the agreement is not between two zero solutions.
  EXPECT_GT(std::fabs(cosim[2000].left_q), 0.5);
}

TEST(PaperScenario, MonolithicAgreesWithTighterSolveToOneInAMillion) {
  const Scenario s = LoadScenario(ScenarioPath("paper.toml"));
  const Scenario tight =
      LoadScenario(ScenarioPath("paper.toml"), {"cosim.rtol=1e-13", "cosim.atol=1e-15"});
  for (const double e : MaxColumnError(Monolithic(s), Monolithic(tight))) EXPECT_LE(e, 1e-6);
  for (const double e : MaxColumnError(Cosim(s), Monolithic(tight))) EXPECT_LE(e, 1e-6);
}

double WorstError(const std::vector<double>& errors) {
  return *std::max_element(errors.begin(), errors.end());
}

void ExpectConvergence(int extrapolation, double min_ratio) {
  // Reference: monolithic on the finest grid (0.25 ms); its rows at 2/1/0.5 ms are dense output.
  const std::vector<std::string> order = {fmt::format("cosim.extrapolation={}", extrapolation)};
  const auto reference =
      Monolithic(LoadScenario(ScenarioPath("pedaling.toml"), {"cosim.step=0.00025"}));
  std::vector<double> errors;
  fmt::print(
      "pedaling, extrapolation {}: h (ms), max error over all columns vs monolithic, ratio\n",
      extrapolation);
  for (const auto& [step, stride] : std::vector<std::pair<const char*, std::size_t>>{
           {"0.002", 8}, {"0.001", 4}, {"0.0005", 2}}) {
    std::vector<std::string> overrides = order;
    overrides.push_back(std::string("cosim.step=") + step);
    const double error = WorstError(MaxColumnError(
        Cosim(LoadScenario(ScenarioPath("pedaling.toml"), overrides)), reference, stride));
    const double ratio = errors.empty() ? NAN : errors.back() / error;
    fmt::print("  {:>6}  {:.4e}  {}\n", std::stod(step) * 1e3, error,
               errors.empty() ? std::string("-")
                              : fmt::format("{:.2f} (order {:.2f})", ratio, std::log2(ratio)));
    if (!errors.empty()) {
      EXPECT_GE(ratio, min_ratio) << "h = " << step;
    }
    errors.push_back(error);
  }
}

TEST(PedalingScenario, ErrorHalvesWithTheStep) { ExpectConvergence(0, 1.8); }

TEST(PedalingScenario, ExtrapolationRaisesTheOrder) { ExpectConvergence(1, 3.0); }

TEST(PedalingScenario, CrankTurnsAboutSevenTimes) {
  const auto rows = Monolithic(LoadScenario(ScenarioPath("pedaling.toml")));
  const double turns = (rows.back().crank_theta - rows.front().crank_theta) / (2 * M_PI);
  EXPECT_GT(turns, 6.0);
  EXPECT_LT(turns, 8.5);
}

TEST(Determinism, SameBytesEveryRunAndWhateverTheCallOrder) {
  const Scenario s = LoadScenario(ScenarioPath("pedaling.toml"), {"cosim.t_end=2"});
  const auto text = [](const std::vector<TrajectoryRow>& rows) {
    std::string all;
    for (const auto& r : rows) all += FormatRow(r);
    return all;
  };
  const std::string first = text(Cosim(s));
  EXPECT_EQ(text(Cosim(s)), first);
  auto reversed = MakeParticipants(s);
  std::reverse(reversed.begin(), reversed.end());
  std::vector<TrajectoryRow> rows;
  RunInProcessCosim(s, std::move(reversed),
                    [&](std::int64_t, const TrajectoryRow& r) { rows.push_back(r); });
  EXPECT_EQ(text(rows), first);
}

TEST(ForceVelocity, VerdictFollowsThePeaks) {
  EXPECT_TRUE(CheckForceVelocity({{1, 3.0, 2.0}, {2, 2.0, 1.0}, {4, 1.0, 0.5}}).left_falls);
  const auto verdict = CheckForceVelocity({{1, 3.0, 2.0}, {2, 2.0, 2.5}, {4, 1.0, 0.5}});
  EXPECT_TRUE(verdict.left_falls);
  EXPECT_FALSE(verdict.right_falls);
}

TEST(ForceVelocity, PaperSweepsOfInertiaAndDamping) {
  for (const char* file : {"sweep_fig7_J.toml", "sweep_fig8_a.toml"}) {
    const Scenario sweep = LoadScenario(ScenarioPath(file), {"cosim.step=0.002", "cosim.t_end=10"});
    std::vector<PeakVelocity> peaks;
    for (std::size_t i = 0; i < sweep.sweep->values.size(); ++i) {
      PeakVelocity peak{sweep.sweep->values[i], 0, 0};
      for (const auto& r : Monolithic(SweepPoint(sweep, i))) {
        peak.left_peak_qdot = std::max(peak.left_peak_qdot, std::fabs(r.left_qdot));
        peak.right_peak_qdot = std::max(peak.right_peak_qdot, std::fabs(r.right_qdot));
      }
      fmt::print("{} {} = {:>5}: peak |q'| left {:.6f} right {:.6f}\n", file, sweep.sweep->key,
                 peak.value, peak.left_peak_qdot, peak.right_peak_qdot);
      peaks.push_back(peak);
    }
    const auto verdict = CheckForceVelocity(peaks);
    // The paper claims angular velocity falls with growing J and a; these sweeps confirm it.
    EXPECT_TRUE(verdict.left_falls) << file;
    EXPECT_TRUE(verdict.right_falls) << file;
  }
}

}  // namespace
}  // namespace kneecosim
