// The window integrator (ARKODE ERKStep with a frozen step sequence): exactness on polynomial
// inputs, bitwise repeatability, a restart that chooses the same steps as a run with history,
// and the property the waveform iteration needs: a tiny change of an input changes the output
// by about as much, not by the integrator's tolerance.

#include "model/one_step_integrator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "model/errors.h"

namespace kneecosim::model {
namespace {

/// q'' = u(t) with an input u the test sets: the knee-like 2-state system of every participant.
struct DrivenMass {
  std::function<double(double)> input = [](double) { return 0.0; };
  OdeRightHandSide Rhs() {
    return [this](double t, std::span<const double> y, std::span<double> ydot) {
      ydot[0] = y[1];
      ydot[1] = input(t);
    };
  }
};

/// The macro points after t0 of a window of `points` steps of h.
std::vector<double> MacroPoints(double t0, double h, int points) {
  std::vector<double> times;
  for (int k = 1; k <= points; ++k) times.push_back(t0 + k * h);
  return times;
}

/// Runs one window and returns the state at every output time (q, q' interleaved).
std::vector<double> RunWindow(OneStepIntegrator& integrator, double t0, std::span<const double> y0,
                              const std::vector<double>& times, StepPlan plan) {
  std::vector<double> out;
  integrator.Run(t0, y0, times, plan, 1e-3, [&](std::size_t index, std::span<const double> y) {
    EXPECT_EQ(index, out.size() / 2);
    out.push_back(y[0]);
    out.push_back(y[1]);
  });
  return out;
}

TEST(OneStepIntegrator, ReproducesAPolynomialInputsExactSolution) {
  // u(t) = 6 t: q = t^3 + q0 + v0 t, a cubic, which a 5th-order method with its degree-4 dense
  // output reproduces to round-off at every macro point, inside steps as at their ends.
  DrivenMass mass;
  mass.input = [](double t) { return 6.0 * t; };
  OneStepIntegrator integrator("cubic", 2, mass.Rhs(), {1e-10, 1e-12}, 5e-3);
  const double y0[2] = {0.5, -1.0};
  const auto times = MacroPoints(0.2, 1e-3, 100);
  const auto out = RunWindow(integrator, 0.2, y0, times, StepPlan::kChoose);
  ASSERT_EQ(out.size(), 200u);
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double t = times[i];
    const double q = 0.5 - (t - 0.2) + (t * t * t - 0.2 * 0.2 * 0.2) - 3 * 0.04 * (t - 0.2);
    const double qdot = -1.0 + 3 * t * t - 3 * 0.04;
    EXPECT_NEAR(out[2 * i], q, 1e-14) << "t = " << t;
    EXPECT_NEAR(out[2 * i + 1], qdot, 1e-14) << "t = " << t;
  }
  // The bound holds: 100 ms in steps of at most 5 ms.
  EXPECT_GE(integrator.steps().size(), 20u);
  for (const double step : integrator.steps()) EXPECT_LE(step, 5e-3 * (1 + 1e-12));
}

TEST(OneStepIntegrator, SameInputsGiveTheSameBitsAndReplayIsTheChosenRun) {
  DrivenMass mass;
  mass.input = [](double t) { return std::atan(std::exp(40 * std::sin(5 * t))); };
  OneStepIntegrator integrator("drive", 2, mass.Rhs(), {1e-10, 1e-12}, 5e-3);
  const double y0[2] = {0.1, 0.0};
  const auto times = MacroPoints(0.3, 1e-3, 100);
  const auto chosen = RunWindow(integrator, 0.3, y0, times, StepPlan::kChoose);
  const auto steps = integrator.steps();
  EXPECT_EQ(RunWindow(integrator, 0.3, y0, times, StepPlan::kReplay), chosen);
  EXPECT_EQ(RunWindow(integrator, 0.3, y0, times, StepPlan::kChoose), chosen);
  EXPECT_EQ(integrator.steps(), steps);
}

/// A participant restarted at a window start (rollback, resume) must choose the steps the
/// uninterrupted one chose there: nothing of earlier windows may leak into the choice.
void ExpectARestartChoosesTheStepsOfARunWithHistory(DrivenMass& mass, double q0, double v0) {
  OneStepIntegrator used("used", 2, mass.Rhs(), {1e-10, 1e-12}, 5e-3);
  const double start[2] = {q0, v0};
  std::vector<double> y(start, start + 2);
  for (int window = 0; window < 5; ++window) {
    const double t0 = 0.1 * window;
    const auto times = MacroPoints(t0, 1e-3, 100);
    const auto out = RunWindow(used, t0, y, times, StepPlan::kChoose);
    RunWindow(used, t0, y, times, StepPlan::kReplay);
    y = {out[out.size() - 2], out.back()};
  }
  const auto times = MacroPoints(0.5, 1e-3, 100);
  const auto with_history = RunWindow(used, 0.5, y, times, StepPlan::kChoose);
  OneStepIntegrator fresh("fresh", 2, mass.Rhs(), {1e-10, 1e-12}, 5e-3);
  EXPECT_EQ(RunWindow(fresh, 0.5, y, times, StepPlan::kChoose), with_history);
  EXPECT_EQ(fresh.steps(), used.steps());
}

TEST(OneStepIntegrator, ARestartChoosesTheStepsOfARunWithHistory) {
  DrivenMass mass;
  // Steps set by the error control...
  mass.input = [](double t) { return std::atan(std::exp(40 * std::sin(5 * t))) - 0.3 * t; };
  ExpectARestartChoosesTheStepsOfARunWithHistory(mass, 0.1, 0.2);
  // ... and by the growth limits alone: a resting crank (zero right-hand side) has no error to
  // control, and ARKODE's first-step growth applies only to its first step ever unless the
  // integrator is re-initialised (an ERKStepReset is not enough).
  mass.input = [](double) { return 0.0; };
  ExpectARestartChoosesTheStepsOfARunWithHistory(mass, 0.1, 0.2);
  ExpectARestartChoosesTheStepsOfARunWithHistory(mass, M_PI / 2, 0.0);
}

TEST(OneStepIntegrator, ATinyInputChangeMovesTheOutputByAsLittle) {
  // The property the waveform iteration needs and an adaptive re-run lacks: the output is a
  // smooth function of the input. A change of 1e-12 in u moves q by about 1e-12 * t^2 / 2, far
  // below the tolerance (1e-10 relative), not by a jump at the level of the tolerance.
  DrivenMass mass;
  double bump = 0.0;
  mass.input = [&](double t) { return std::atan(std::exp(40 * std::sin(5 * t))) + bump; };
  OneStepIntegrator integrator("smooth", 2, mass.Rhs(), {1e-10, 1e-12}, 5e-3);
  const double y0[2] = {0.0, 0.0};
  const auto times = MacroPoints(0.0, 1e-3, 100);
  const auto base = RunWindow(integrator, 0.0, y0, times, StepPlan::kChoose);
  bump = 1e-12;
  const auto bumped = RunWindow(integrator, 0.0, y0, times, StepPlan::kReplay);
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double t = times[i];
    EXPECT_NEAR(bumped[2 * i] - base[2 * i], 1e-12 * t * t / 2, 1e-15) << "t = " << t;
    EXPECT_NEAR(bumped[2 * i + 1] - base[2 * i + 1], 1e-12 * t, 1e-15) << "t = " << t;
  }
}

TEST(OneStepIntegrator, ReplayNeedsTheWindowItRecorded) {
  DrivenMass mass;
  OneStepIntegrator integrator("mass", 2, mass.Rhs(), {1e-10, 1e-12});
  const double y0[2] = {0.0, 0.0};
  EXPECT_THROW(RunWindow(integrator, 0.0, y0, MacroPoints(0.0, 1e-3, 10), StepPlan::kReplay),
               SolverError);
  RunWindow(integrator, 0.0, y0, MacroPoints(0.0, 1e-3, 10), StepPlan::kChoose);
  EXPECT_THROW(RunWindow(integrator, 0.01, y0, MacroPoints(0.01, 1e-3, 10), StepPlan::kReplay),
               SolverError);
}

TEST(OneStepIntegrator, ExceptionInRightHandSideIsRethrownUnchanged) {
  OneStepIntegrator integrator("thrower", 1,
                               [](double t, std::span<const double>, std::span<double> ydot) {
                                 if (t > 0.05) throw std::invalid_argument("drive undefined");
                                 ydot[0] = 1.0;
                               },
                               {1e-10, 1e-12});
  const double y0[1] = {0.0};
  const std::vector<double> times = {0.1};
  EXPECT_THROW(integrator.Run(0.0, y0, times, StepPlan::kChoose, 1e-3, [](std::size_t, auto) {}),
               std::invalid_argument);
}

TEST(OneStepIntegrator, FailingSolveNamesTheCall) {
  // An exploding right-hand side: the step shrinks until ERKStep gives up.
  OneStepIntegrator integrator(
      "blowup", 1,
      [](double, std::span<const double> y, std::span<double> ydot) { ydot[0] = y[0] * y[0]; },
      {1e-10, 1e-12});
  const double y0[1] = {1.0};
  const std::vector<double> times = {2.0};
  try {
    integrator.Run(0.0, y0, times, StepPlan::kChoose, 1e-3, [](std::size_t, auto) {});
    FAIL() << "no SolverError";
  } catch (const SolverError& error) {
    EXPECT_NE(std::string(error.what()).find("blowup: ERKStep failed between t = 0 and 2"),
              std::string::npos)
        << error.what();
  }
}

}  // namespace
}  // namespace kneecosim::model
