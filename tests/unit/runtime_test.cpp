// Runtime pieces: the Hermite interpolant, the (role, step) input store, and the trajectory
// assembler that turns samples arriving in any order into rows in step order.

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "model/errors.h"
#include "runtime/trajectory.h"
#include "runtime/waveform.h"

namespace kneecosim {
namespace {

TEST(CubicHermite, ExactForCubics) {
  const auto f = [](double t) { return 2 * t * t * t - t * t + 3 * t - 1; };
  const auto df = [](double t) { return 6 * t * t - 2 * t + 3; };
  const double t0 = 0.4, h = 0.25;
  for (double t = t0; t <= t0 + h; t += h / 7) {
    const HermiteValue v = CubicHermite(t0, h, f(t0), df(t0), f(t0 + h), df(t0 + h), t);
    EXPECT_NEAR(v.value, f(t), 1e-13);
    EXPECT_NEAR(v.rate, df(t), 1e-12);
  }
}

TEST(FormatRow, RoundTripExact) {
  TrajectoryRow row;
  row.t_s = 0.1;
  row.left_q = 1.0 / 3.0;
  row.crank_omega = -2.5e-300;
  const std::string text = FormatRow(row);
  double t = 0, q = 0, omega = 0;
  ASSERT_EQ(std::sscanf(text.c_str(), "%lf,%lf,%*f,%*f,%*f,%*f,%*f,%*f,%lf", &t, &q, &omega), 3);
  EXPECT_EQ(t, 0.1);
  EXPECT_EQ(q, 1.0 / 3.0);
  EXPECT_EQ(omega, -2.5e-300);
  EXPECT_EQ(text.back(), '\n');
}

}  // namespace
}  // namespace kneecosim

namespace kneecosim {
namespace {

TEST(WindowStalled, ResidualsThatStopHalvingAfterFallingAreAStall) {
  // The noise floor of an integrator that re-chooses its steps every iteration (main before
  // the window integrator was frozen): 2e-10 again and again.
  const std::vector<double> noisy = {0.39, 3.7e-4, 9.4e-6, 3.9e-8, 2.1e-10, 1.9e-10, 2.2e-10};
  EXPECT_FALSE(WindowStalled(std::span(noisy).first(5)));
  EXPECT_FALSE(WindowStalled(std::span(noisy).first(6)));  // one iteration without halving
  EXPECT_TRUE(WindowStalled(noisy));                       // two
}

TEST(WindowStalled, AnEarlyHumpIsNotAStall) {
  // Measured: pedaling with crank.stiffness=1000, link_damping=10, cosim.window=500: the
  // residuals stagnate for two iterations before waveform relaxation's superlinear phase.
  const std::vector<double> hump = {66, 65, 39, 30, 13, 1.5, 0.31, 7.7e-3, 5.0e-4, 5.6e-5, 3.5e-5};
  for (std::size_t n = 1; n <= hump.size(); ++n) {
    EXPECT_FALSE(WindowStalled(std::span(hump).first(n))) << n << " iterations";
  }
  // Contracting steadily, or too few iterations to tell: no stall either.
  EXPECT_FALSE(WindowStalled(std::vector<double>{1.0, 0.4, 0.15, 0.06, 0.02}));
  EXPECT_FALSE(WindowStalled(std::vector<double>{1e-12, 1e-12}));
  // A NaN residual is never taken for a stall (the window fails at max_iterations instead).
  EXPECT_FALSE(WindowStalled(std::vector<double>{1.0, 1e-6, NAN, NAN}));
}

}  // namespace
}  // namespace kneecosim
