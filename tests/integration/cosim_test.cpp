// In-process co-simulation against the monolithic reference: agreement on the paper scenario,
// first-order convergence on the pedaling scenario, and bitwise determinism.

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "config/scenario_loader.h"
#include "orchestrator/checkpoint_file.h"
#include "orchestrator/participants.h"
#include "orchestrator/sweep.h"
#include "runtime/lockstep.h"
#include "runtime/monolithic.h"

namespace kneecosim {
namespace {

std::string ScenarioPath(const char* name) {
  return std::string(KNEECOSIM_SOURCE_DIR) + "/scenarios/" + name;
}

std::vector<TrajectoryRow> Cosim(const Scenario& s, SteppingStats* stats = nullptr) {
  std::vector<TrajectoryRow> rows;
  const SteppingStats result = RunInProcessCosim(
      s, MakeParticipants(s), [&](std::int64_t, const TrajectoryRow& r) { rows.push_back(r); });
  if (stats != nullptr) *stats = result;
  return rows;
}

/// SHA-256 of the trajectory.csv text of `rows`.
std::string CsvSha256(const std::vector<TrajectoryRow>& rows) {
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / fmt::format("kneecosim-sha-{}.csv", getpid());
  {
    std::ofstream out(file, std::ios::binary);
    out << kTrajectoryHeader << "\n";
    for (const auto& r : rows) out << FormatRow(r);
  }
  const std::string sha = Sha256OfFile(file);
  std::filesystem::remove(file);
  return sha;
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
  const std::vector<std::string> order = {"cosim.scheme=jacobi",
                                          fmt::format("cosim.extrapolation={}", extrapolation)};
  const auto reference =
      Monolithic(LoadScenario(ScenarioPath("pedaling.toml"), {"cosim.step=0.00025"}));
  std::vector<double> errors;
  fmt::print(
      "pedaling, jacobi, extrapolation {}: h (ms), max error over all columns vs monolithic, "
      "ratio\n",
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

namespace kneecosim {
namespace {

// ---- Windowed waveform iteration (docs/waveform.md), the default scheme.

std::vector<TrajectoryRow> Reference(const Scenario& s) {
  std::vector<TrajectoryRow> rows;
  RunReference(s, [&](std::int64_t, const TrajectoryRow& r) { rows.push_back(r); });
  return rows;
}

/// The largest error over the six state columns (q, q' of both knees, theta, theta').
double WorstStateError(const std::vector<double>& errors) {
  return std::max({errors[1], errors[2], errors[4], errors[5], errors[7], errors[8]});
}

TEST(Reference, AgreesWithItselfOnAGridTwiceAsFine) {
  // The tight reference must be far tighter than the errors measured against it (1e-11 and up).
  const Scenario s = LoadScenario(ScenarioPath("pedaling.toml"), {"cosim.t_end=3"});
  const Scenario fine =
      LoadScenario(ScenarioPath("pedaling.toml"), {"cosim.t_end=3", "cosim.step=0.0005"});
  const double difference = WorstStateError(MaxColumnError(Reference(s), Reference(fine), 2));
  fmt::print("reference at h = 1 ms against h = 0.5 ms: {:.2e}\n", difference);
  EXPECT_LE(difference, 2e-12);
}

TEST(Waveform, DefaultsAreWithinOneInAHundredMillionOfTheReference) {
  for (const char* kinematics : {"cosine", "planar"}) {
    const Scenario s = LoadScenario(ScenarioPath("pedaling.toml"),
                                    {std::string("crank.kinematics=") + kinematics});
    ASSERT_EQ(s.cosim.scheme, CosimScheme::kWaveform);
    SteppingStats stats;
    const auto error = MaxColumnError(Cosim(s, &stats), Reference(s));
    fmt::print(
        "pedaling ({}) waveform vs reference, worst state column: {:.3e}; {:.2f} iterations per "
        "window (max {}), residual accepted {:.2e}\n",
        kinematics, WorstStateError(error), stats.scheme.MeanIterations(),
        stats.scheme.max_iterations, stats.scheme.max_residual_accepted);
    for (const std::size_t column : {1, 2, 4, 5, 7, 8}) EXPECT_LE(error[column], 1e-8) << column;
    EXPECT_EQ(stats.scheme.windows, 100);
    EXPECT_GE(stats.scheme.MeanIterations(), 2.0);  // coupled: at least one correction
    EXPECT_LE(stats.scheme.max_iterations, 8);
    EXPECT_LE(stats.scheme.max_residual_accepted, 1e-10);
  }
}

TEST(Waveform, ErrorFollowsTheIntegratorsToleranceAndStaysWithinTwiceMonolithic) {
  // rtol 1e-8, 1e-10, 1e-12 with atol = rtol / 100 (docs/waveform.md, the table and the plot).
  const std::vector<std::pair<const char*, std::vector<std::string>>> cases = {
      {"pedaling.toml", {}}, {"pedaling.toml", {"crank.kinematics=planar"}}, {"paper.toml", {}}};
  for (const auto& [file, extra] : cases) {
    const auto reference = Reference(LoadScenario(ScenarioPath(file), extra));
    double previous = 1.0;
    for (const char* rtol : {"1e-8", "1e-10", "1e-12"}) {
      std::vector<std::string> overrides = extra;
      overrides.push_back(std::string("cosim.rtol=") + rtol);
      overrides.push_back(fmt::format("cosim.atol={}", std::stod(rtol) / 100));
      const Scenario s = LoadScenario(ScenarioPath(file), overrides);
      const double cosim = WorstStateError(MaxColumnError(Cosim(s), reference));
      const double monolithic = WorstStateError(MaxColumnError(Monolithic(s), reference));
      fmt::print("{} {} rtol {}: waveform {:.3e}, monolithic {:.3e} ({:.2f} x)\n", file,
                 extra.empty() ? "" : extra[0], rtol, cosim, monolithic, cosim / monolithic);
      EXPECT_LT(cosim, previous) << file << " rtol " << rtol;
      EXPECT_LE(cosim, 2 * monolithic) << file << " rtol " << rtol;
      previous = cosim;
    }
  }
}

TEST(Waveform, ErrorFallsAsTheIterationToleranceFalls) {
  const Scenario defaults = LoadScenario(ScenarioPath("pedaling.toml"));
  const auto reference = Reference(defaults);
  double previous = 1.0;
  double previous_iterations = 0.0;
  // Down to the integrator's own error (1.7e-9 at the default rtol), reached at 1e-8.
  for (const char* tolerance : {"1e-1", "1e-2", "1e-4", "1e-6"}) {
    SteppingStats stats;
    const double error =
        WorstError(MaxColumnError(Cosim(LoadScenario(ScenarioPath("pedaling.toml"),
                                                     {std::string("cosim.tolerance=") + tolerance}),
                                        &stats),
                                  reference));
    fmt::print("pedaling waveform, tolerance {}: error {:.3e}, {:.2f} iterations per window\n",
               tolerance, error, stats.scheme.MeanIterations());
    EXPECT_LT(error, previous) << tolerance;
    EXPECT_GT(stats.scheme.MeanIterations(), previous_iterations) << tolerance;
    previous = error;
    previous_iterations = stats.scheme.MeanIterations();
  }
}

TEST(Waveform, TheIterationContractsToRoundOffOnBothMaps) {
  // cosim.tolerance = 1e-13: the window's outputs are a smooth function of its inputs, so the
  // iteration contracts below the integrator's tolerance (rtol 1e-10) down to round-off.
  for (const char* kinematics : {"cosine", "planar"}) {
    SteppingStats stats;
    const Scenario s =
        LoadScenario(ScenarioPath("pedaling.toml"),
                     {"cosim.tolerance=1e-13", std::string("crank.kinematics=") + kinematics});
    Cosim(s, &stats);
    fmt::print("pedaling ({}), tolerance 1e-13: {:.2f} iterations per window (max {})\n",
               kinematics, stats.scheme.MeanIterations(), stats.scheme.max_iterations);
    EXPECT_EQ(stats.scheme.windows, 100);
    EXPECT_LE(stats.scheme.max_residual_accepted, 1e-13);
    EXPECT_LE(stats.scheme.max_iterations, 10);
  }
}

TEST(Waveform, UncoupledPaperScenarioTakesOneIterationPerWindow) {
  SteppingStats stats;
  const Scenario s = LoadScenario(ScenarioPath("paper.toml"));
  Cosim(s, &stats);
  EXPECT_EQ(stats.scheme.windows, 100);
  EXPECT_EQ(stats.scheme.max_iterations, 1);
  EXPECT_DOUBLE_EQ(stats.scheme.ExchangesPerStep(stats.steps), 0.01);
}

TEST(Waveform, WindowLongerThanTheDelayIteratesTheTauLink) {
  // W = 250 > tau / h = 100: the right leg reads the left leg's samples of the window being
  // iterated (their guess in iteration 1), so even the uncoupled paper scenario takes two.
  const Scenario s = LoadScenario(ScenarioPath("paper.toml"), {"cosim.window=250"});
  SteppingStats stats;
  const auto error = MaxColumnError(Cosim(s, &stats), Monolithic(s));
  for (const double e : error) EXPECT_LE(e, 1e-7);
  EXPECT_EQ(stats.scheme.windows, 40);
  EXPECT_EQ(stats.scheme.max_iterations, 2);
  const Scenario pedaling = LoadScenario(ScenarioPath("pedaling.toml"), {"cosim.window=250"});
  for (const double e : MaxColumnError(Cosim(pedaling), Monolithic(pedaling))) EXPECT_LE(e, 2e-7);
}

TEST(Waveform, NonConvergenceFailsNamingTheWindowAndEachResidual) {
  const Scenario s = LoadScenario(ScenarioPath("pedaling.toml"),
                                  {"cosim.max_iterations=2", "cosim.tolerance=1e-14"});
  std::vector<TrajectoryRow> rows;
  try {
    RunInProcessCosim(s, MakeParticipants(s),
                      [&](std::int64_t, const TrajectoryRow& r) { rows.push_back(r); });
    FAIL() << "no ConvergenceError";
  } catch (const ConvergenceError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("window 0 (t = 0 to 0.1 s"), std::string::npos) << what;
    EXPECT_NE(what.find("did not converge in 2 iterations"), std::string::npos) << what;
    for (const char* role : {"left_leg", "right_leg", "crank"}) {
      EXPECT_NE(what.find(role), std::string::npos) << what;
    }
  }
  EXPECT_EQ(rows.size(), 1u);  // only the converged row t = 0
}

/// A participant whose outputs carry noise of the given amplitude that changes with every
/// iteration: what an adaptive integrator that re-chooses its steps in every iteration gave.
class NoisyParticipant final : public ForwardingParticipant {
 public:
  NoisyParticipant(std::unique_ptr<Participant> inner, double amplitude)
      : ForwardingParticipant(std::move(inner)), amplitude_(amplitude) {}
  std::vector<Sample> Integrate(const WindowInputs& inputs) override {
    std::vector<Sample> points = ForwardingParticipant::Integrate(inputs);
    const double noise = (inputs.iteration() % 2 == 0 ? 1 : -1) * amplitude_;
    for (Sample& point : points) {
      if (auto* crank = std::get_if<CrankState>(&point)) crank->theta_rad += noise;
    }
    return points;
  }

 private:
  double amplitude_;
};

/// The participants of `s`, the crank's outputs with noise of `amplitude`.
std::vector<std::unique_ptr<Participant>> WithNoisyCrank(const Scenario& s, double amplitude) {
  auto participants = MakeParticipants(s);
  for (auto& participant : participants) {
    if (participant->role() == Role::kCrank) {
      participant = std::make_unique<NoisyParticipant>(std::move(participant), amplitude);
    }
  }
  return participants;
}

TEST(Waveform, AStallIsNamedAtOnceWithItsResidualsAndAToleranceThatWorks) {
  const Scenario s = LoadScenario(ScenarioPath("pedaling.toml"), {"cosim.t_end=1"});
  std::vector<TrajectoryRow> rows;
  std::string advised;
  try {
    RunInProcessCosim(s, WithNoisyCrank(s, 1e-9),
                      [&](std::int64_t, const TrajectoryRow& r) { rows.push_back(r); });
    FAIL() << "no ConvergenceError";
  } catch (const ConvergenceError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("window 0 (t = 0 to 0.1 s"), std::string::npos) << what;
    // At once: within a few iterations of reaching the noise, not at cosim.max_iterations.
    EXPECT_NE(what.find("stopped converging at iteration 7"), std::string::npos) << what;
    EXPECT_NE(what.find("did not halve in two iterations (by iteration: 0.39, "), std::string::npos)
        << what;
    EXPECT_NE(what.find("more iterations (cosim.max_iterations) will not help"), std::string::npos)
        << what;
    const std::string advice = "raise cosim.tolerance to ";
    const std::size_t at = what.find(advice);
    ASSERT_NE(at, std::string::npos) << what;
    advised =
        what.substr(at + advice.size(), what.find(' ', at + advice.size()) - at - advice.size());
  }
  EXPECT_EQ(rows.size(), 1u);  // only the converged row t = 0
  // The advice works: the same noise under the advised tolerance converges.
  const Scenario advised_scenario =
      LoadScenario(ScenarioPath("pedaling.toml"), {"cosim.t_end=1", "cosim.tolerance=" + advised});
  EXPECT_GT(advised_scenario.cosim.tolerance, 1e-9);
  EXPECT_EQ(RunInProcessCosim(advised_scenario, WithNoisyCrank(advised_scenario, 1e-9),
                              [](std::int64_t, const TrajectoryRow&) {})
                .scheme.windows,
            10);
}

TEST(Jacobi, BytesOfTheJacobiSchemeDidNotChange) {
  // The SHA-256 of trajectory.csv that the per-step Jacobi scheme gave before waveform
  // iteration existed (docs/waveform.md).
  EXPECT_EQ(CsvSha256(Cosim(LoadScenario(ScenarioPath("paper.toml"), {"cosim.scheme=jacobi"}))),
            "94ef8aaa608495f0495713019975cad1bc67ccc19d41ca666b4b4f7452fb9b56");
  EXPECT_EQ(CsvSha256(Cosim(LoadScenario(ScenarioPath("pedaling.toml"), {"cosim.scheme=jacobi"}))),
            "12182c41b35667002a416a4cf7c47acf53d8d6d25705f0479a8343de691a01dc");
  EXPECT_EQ(CsvSha256(Cosim(LoadScenario(ScenarioPath("pedaling.toml"),
                                         {"cosim.scheme=jacobi", "cosim.extrapolation=1"}))),
            "38b53b6e8035ec44c8dd468da87803750b65e79ec8a5a97325036346a5487d38");
  EXPECT_EQ(CsvSha256(Cosim(LoadScenario(ScenarioPath("pedaling.toml"),
                                         {"cosim.scheme=jacobi", "crank.kinematics=planar"}))),
            "03c53f1693241001643b3c2af3843e26c145de2e2740cc744082fc782324f580");
}

/// Every restart point of an uninterrupted run of `s` (the rows, stats and checkpoints), then
/// for a few of them a run going on from that point's checkpoint, written to JSON and read back
/// as `kneecosim resume` does: its rows after the point and its stats must be the uninterrupted
/// run's, bit for bit.
void ExpectRestartsGiveTheSameBytes(const Scenario& s) {
  std::vector<TrajectoryRow> full;
  std::vector<RecorderCheckpoint> checkpoints;
  const SteppingStats uninterrupted = RunInProcessCosim(
      s, MakeParticipants(s),
      StepIo{[&](std::int64_t, const TrajectoryRow& r) { full.push_back(r); },
             {},
             [&](std::int64_t step, const std::function<RecorderCheckpoint()>& take, bool final) {
               EXPECT_FALSE(final);
               checkpoints.push_back(take());
               EXPECT_EQ(checkpoints.back().point.step, step);
             },
             nullptr,
             {}});
  const std::int64_t every = s.CheckpointSteps();
  ASSERT_EQ(static_cast<std::int64_t>(checkpoints.size()), (s.StepCount() - 1) / every);
  for (std::size_t i = 0; i < checkpoints.size(); ++i) {
    EXPECT_EQ(checkpoints[i].point.step, static_cast<std::int64_t>(i + 1) * every);
  }
  const std::size_t picks[] = {0, checkpoints.size() / 3, checkpoints.size() - 1};
  for (const std::size_t pick : picks) {
    CheckpointFile file;
    file.checkpoint = checkpoints[pick];
    const CheckpointFile back = CheckpointFromJson(CheckpointToJson(file), "test");
    ASSERT_EQ(back.checkpoint.point.samples.size(), checkpoints[pick].point.samples.size());
    const std::int64_t from = back.checkpoint.point.step;
    std::vector<TrajectoryRow> rest;
    const SteppingStats resumed = RunInProcessCosim(
        s, MakeParticipants(s),
        StepIo{[&](std::int64_t step, const TrajectoryRow& r) {
                 EXPECT_EQ(step, from + 1 + static_cast<std::int64_t>(rest.size()));
                 rest.push_back(r);
               },
               {},
               {},
               &back.checkpoint,
               {}});
    ASSERT_EQ(static_cast<std::int64_t>(rest.size()), s.StepCount() - from) << "from " << from;
    std::vector<TrajectoryRow> joined(full.begin(), full.begin() + from + 1);
    joined.insert(joined.end(), rest.begin(), rest.end());
    EXPECT_EQ(CsvSha256(joined), CsvSha256(full)) << "resumed from step " << from;
    EXPECT_EQ(resumed.scheme.iterations, uninterrupted.scheme.iterations);
    EXPECT_EQ(resumed.scheme.windows, uninterrupted.scheme.windows);
    EXPECT_EQ(resumed.scheme.waveforms, uninterrupted.scheme.waveforms);
    EXPECT_EQ(resumed.scheme.iteration_histogram, uninterrupted.scheme.iteration_histogram);
    EXPECT_EQ(resumed.scheme.max_residual_accepted, uninterrupted.scheme.max_residual_accepted);
    EXPECT_EQ(resumed.first_step, from);
  }
}

TEST(Restart, WaveformPedalingGoesOnFromAnyWindowStartToTheSameBytes) {
  ExpectRestartsGiveTheSameBytes(LoadScenario(ScenarioPath("pedaling.toml"), {"cosim.t_end=2"}));
}

TEST(Restart, WindowLongerThanTheDelayAndCheckpointsEveryOtherWindow) {
  // W = 150 > tau / h: the restart point must hold the left leg's samples the tau link reads.
  ExpectRestartsGiveTheSameBytes(
      LoadScenario(ScenarioPath("pedaling.toml"),
                   {"cosim.t_end=3", "cosim.window=150", "cosim.checkpoint_every=300"}));
}

TEST(Restart, JacobiWithExtrapolationCheckpointsEveryTauOverH) {
  const Scenario s =
      LoadScenario(ScenarioPath("pedaling.toml"),
                   {"cosim.t_end=1", "cosim.scheme=jacobi", "cosim.extrapolation=1"});
  EXPECT_EQ(s.CheckpointSteps(), s.DelaySteps());
  ExpectRestartsGiveTheSameBytes(s);
}

TEST(Restart, PaperScenarioFromTheFirstWindowKeepsTheLeftLegsHistory) {
  // The first restart point (step 100) still reads the left leg's history t < 0 over tau.
  ExpectRestartsGiveTheSameBytes(LoadScenario(ScenarioPath("paper.toml"), {"cosim.t_end=1"}));
}

TEST(Restart, CheckpointEveryMustBeAMultipleOfTheWindow) {
  try {
    LoadScenario(ScenarioPath("pedaling.toml"), {"cosim.checkpoint_every=150"});
    FAIL() << "no ConfigError";
  } catch (const ConfigError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("cosim.checkpoint_every = 150"), std::string::npos) << what;
    EXPECT_NE(what.find("multiple of the window, 100 steps"), std::string::npos) << what;
  }
}

TEST(Restart, CheckpointFileRefusesWhatIsNotOne) {
  EXPECT_THROW(CheckpointFromJson("{\"format\": 1}", "x/checkpoint"), ConfigError);
  EXPECT_THROW(CheckpointFromJson("not json", "x/checkpoint"), ConfigError);
  try {
    CheckpointFromJson("{\"format\": 7}", "x/checkpoint");
    FAIL();
  } catch (const ConfigError& error) {
    EXPECT_NE(std::string(error.what()).find("x/checkpoint: not a kneecosim checkpoint: format 7"),
              std::string::npos)
        << error.what();
  }
}

}  // namespace
}  // namespace kneecosim
