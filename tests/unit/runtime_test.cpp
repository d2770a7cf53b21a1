// Runtime pieces: the Hermite interpolant, the (role, step) input store, and the trajectory
// assembler that turns samples arriving in any order into rows in step order.

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "model/errors.h"
#include "runtime/waveform.h"
#include "runtime/trajectory.h"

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
