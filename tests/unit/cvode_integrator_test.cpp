// The CVODE wrapper: accuracy on an ODE with a known solution, stop times, re-initialisation,
// and exceptions from the right-hand side carried across the C callback.

#include "model/cvode_integrator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "model/errors.h"

namespace kneecosim::model {
namespace {

TEST(CvodeIntegrator, HarmonicOscillatorToTolerance) {
  CvodeIntegrator integrator("oscillator", 2,
                             [](double, std::span<const double> y, std::span<double> ydot) {
                               ydot[0] = y[1];
                               ydot[1] = -y[0];
                             },
                             {1e-10, 1e-12});
  const double y0[2] = {1.0, 0.0};
  integrator.Reinitialize(0.0, y0);
  for (int k = 1; k <= 100; ++k) {
    const auto y = integrator.AdvanceTo(0.05 * k);
    ASSERT_NEAR(y[0], std::cos(0.05 * k), 1e-8);
    ASSERT_NEAR(y[1], -std::sin(0.05 * k), 1e-8);
  }
  EXPECT_GT(integrator.internal_steps(), 0);
}

TEST(CvodeIntegrator, ReinitializeRestartsFromGivenState) {
  CvodeIntegrator integrator(
      "decay", 1,
      [](double, std::span<const double> y, std::span<double> ydot) { ydot[0] = -y[0]; },
      {1e-10, 1e-12});
  const double one[1] = {1.0};
  integrator.Reinitialize(0.0, one);
  integrator.AdvanceTo(1.0);
  const double two[1] = {2.0};
  integrator.Reinitialize(5.0, two);
  EXPECT_NEAR(integrator.AdvanceTo(6.0)[0], 2.0 * std::exp(-1.0), 1e-8);
}

TEST(CvodeIntegrator, ExceptionInRightHandSideIsRethrownUnchanged) {
  CvodeIntegrator integrator("thrower", 1,
                             [](double t, std::span<const double>, std::span<double> ydot) {
                               if (t > 0.5) throw std::domain_error("boom at t > 0.5");
                               ydot[0] = 1.0;
                             },
                             {1e-10, 1e-12});
  const double zero[1] = {0.0};
  integrator.Reinitialize(0.0, zero);
  EXPECT_THROW(integrator.AdvanceTo(1.0), std::domain_error);
}

TEST(CvodeIntegrator, FailingSolveNamesCallAndFlag) {
  CvodeIntegrator integrator(
      "blowup", 1,
      [](double, std::span<const double> y, std::span<double> ydot) { ydot[0] = y[0] * y[0]; },
      {1e-10, 1e-12});
  const double one[1] = {1.0};
  integrator.Reinitialize(0.0, one);  // y = 1 / (1 - t): blows up at t = 1
  try {
    integrator.AdvanceTo(2.0);
    FAIL() << "expected a SolverError";
  } catch (const SolverError& error) {
    EXPECT_NE(std::string(error.what()).find("blowup: CVode failed with flag"), std::string::npos)
        << error.what();
  }
}

}  // namespace
}  // namespace kneecosim::model
