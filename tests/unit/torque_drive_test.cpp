// T(t, x) and dT/dt: hand-derived values, the limits where |v| = 1, the 0/0 point, a NaN-free
// dense grid, and dT/dt against central finite differences.

#include "model/torque_drive.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace kneecosim::model {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Sech, MatchesDefinitionAndNeverOverflows) {
  EXPECT_DOUBLE_EQ(Sech(0.0), 1.0);
  EXPECT_NEAR(Sech(1.0), 1.0 / std::cosh(1.0), 3e-16);
  EXPECT_NEAR(Sech(-2.5), 1.0 / std::cosh(2.5), 3e-16);
  EXPECT_EQ(Sech(1e6), 0.0);
  EXPECT_EQ(Sech(-INFINITY), 0.0);
}

TEST(KinkFactor, LimitsAtVanishingVelocityFactor) {
  EXPECT_DOUBLE_EQ(KinkFactor(1.0, 0.0), kPi / 2);
  EXPECT_DOUBLE_EQ(KinkFactor(-1.0, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(KinkFactor(0.0, 0.0), kPi / 4);  // the 0/0 point
  EXPECT_DOUBLE_EQ(KinkFactor(0.0, 0.3), kPi / 4);
  EXPECT_NEAR(KinkFactor(800.0, 1.0), kPi / 2, 1e-15);  // exp(800) would overflow
  EXPECT_EQ(KinkFactor(-800.0, 1.0), 0.0);
}

TEST(KinkFactor, MatchesNaiveFormulaWhereThatIsSafe) {
  for (double z = -30.0; z <= 30.0; z += 0.37) {
    EXPECT_NEAR(KinkFactor(z * 0.5, 0.5), std::atan(std::exp(z)), 1e-15) << "z = " << z;
  }
}

TEST(TorqueDrive, HandDerivedValueAtTimeZero) {
  // t = 0: v = 0, z = x, T = atan(e^x) sech(x + tau).
  const TorqueDriveParams p{2.0, 0.1, 5.0};
  const TorqueSample s = EvaluateTorqueDrive(p, 0.0);
  EXPECT_NEAR(s.torque, std::atan(std::exp(2.0)) / std::cosh(2.1), 1e-15);
  // dT/dt at 0: kink part sech(x)/2 * dz/dt with dz/dt = -t v' - v + ... = 0 at t = 0 (v = 0),
  // soliton part atan(e^x) sech(2.1) tanh(2.1).
  EXPECT_NEAR(s.torque_rate, std::atan(std::exp(2.0)) / std::cosh(2.1) * std::tanh(2.1), 1e-15);
}

TEST(TorqueDrive, HandDerivedValueAtGenericPoint) {
  const TorqueDriveParams p{3.0, 0.1, 5.0};
  const double t = 0.7;
  const double v = std::sin(5 * t);
  const double z = (3.0 - t * v) / std::sqrt(1 - v * v);
  EXPECT_NEAR(EvaluateTorqueDrive(p, t).torque, std::atan(std::exp(z)) / std::cosh(3.0 - t + 0.1),
              1e-14);
}

TEST(TorqueDrive, LimitWhereVelocityIsExactlyOne) {
  // Find t where sin(5 t) rounds to exactly +1 or -1 in double precision.
  int found = 0;
  for (int n = -3; n <= 15; ++n) {
    const double t = (kPi / 2 + n * kPi) / 5.0;
    const double v = std::sin(5.0 * t);
    if (std::fabs(v) != 1.0) continue;
    ++found;
    for (const double x : {0.0, 1.0, 2.0, 8.0}) {
      const TorqueDriveParams p{x, 0.1, 5.0};
      const TorqueSample s = EvaluateTorqueDrive(p, t);
      const double xi = x - t * v;
      const double kink = xi > 0 ? kPi / 2 : xi < 0 ? 0.0 : kPi / 4;
      EXPECT_DOUBLE_EQ(s.torque, kink * Sech(x - t + 0.1)) << "t = " << t << " x = " << x;
      EXPECT_TRUE(std::isfinite(s.torque_rate));
    }
  }
  EXPECT_GT(found, 2) << "no grid point with |v| == 1 exactly: the limit branch is untested";
}

TEST(TorqueDrive, ZeroOverZeroPointGivesQuarterPi) {
  // |v| = 1 and x - t v = 0: choose t with sin(5t) == 1 exactly and x = t.
  for (int n = 0; n <= 15; ++n) {
    const double t = (kPi / 2 + 2 * n * kPi) / 5.0;
    if (std::sin(5.0 * t) != 1.0) continue;
    const TorqueDriveParams p{t, 0.1, 5.0};
    const TorqueSample s = EvaluateTorqueDrive(p, t);
    EXPECT_DOUBLE_EQ(s.torque, kPi / 4 * Sech(0.1));
    EXPECT_TRUE(std::isfinite(s.torque_rate));
    return;
  }
  GTEST_FAIL() << "no t with sin(5t) == 1 exactly found";
}

TEST(TorqueDrive, NanFreeOnDenseGrid) {
  long points = 0;
  for (int i = 0; i <= 4200; ++i) {
    const double t = -1.0 + 21.0 * i / 4200.0;
    for (int j = 0; j <= 200; ++j) {
      const TorqueDriveParams p{10.0 * j / 200.0, 0.1, 5.0};
      const TorqueSample s = EvaluateTorqueDrive(p, t);
      ASSERT_TRUE(std::isfinite(s.torque)) << "t = " << t << " x = " << p.muscle_length_change_cm;
      ASSERT_TRUE(std::isfinite(s.torque_rate))
          << "t = " << t << " x = " << p.muscle_length_change_cm;
      ASSERT_GE(s.torque, 0.0);
      ASSERT_LE(s.torque, kPi / 2);
      ++points;
    }
  }
  EXPECT_EQ(points, 4201L * 201L);
}

TEST(TorqueDrive, RateMatchesFiniteDifferences) {
  // Away from |v| = 1 (where the kink jumps steeply) central differences converge as h^2.
  const double h = 1e-6;
  int checked = 0;
  for (const double x : {1.0, 2.0, 4.0, 8.0}) {
    const TorqueDriveParams p{x, 0.1, 5.0};
    for (double t = -1.0; t <= 20.0; t += 0.0137) {
      if (std::fabs(std::cos(5.0 * t)) < 0.2) continue;
      const double fd =
          (EvaluateTorqueDrive(p, t + h).torque - EvaluateTorqueDrive(p, t - h).torque) / (2 * h);
      const double analytic = EvaluateTorqueDrive(p, t).torque_rate;
      EXPECT_NEAR(analytic, fd, 1e-6 * std::max(1.0, std::fabs(fd))) << "x = " << x << " t = " << t;
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(SineGordonKinkAndSoliton, MatchPaperFormulas) {
  const TorqueDriveParams p{2.0, 0.1, 5.0};
  const double t = 0.3, x = 1.5;
  const double v = std::sin(5 * t);
  EXPECT_NEAR(SineGordonKink(p, x, t), 4 * std::atan(std::exp((x - t * v) / std::sqrt(1 - v * v))),
              1e-14);
  EXPECT_NEAR(KdvSoliton(p, x, t), 1 / std::cosh(x - t + 0.1), 1e-15);
}

}  // namespace
}  // namespace kneecosim::model
