// Knee and crank dynamics: hand-derived values, the pedal maps against finite differences, and
// energy conservation of the unforced, undamped crank-knee system solved by the monolithic code.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "model/crank.h"
#include "model/errors.h"
#include "model/knee.h"
#include "runtime/monolithic.h"

namespace kneecosim {
namespace {

using model::Side;

TEST(Knee, AccelerationFromEquation) {
  const model::KneeParams knee{2.0, 3.0, 4.0};
  // J q'' = drive + u - a q' - b q^3 = 1 + 0.5 - 3*0.2 - 4*0.125 = 0.4
  EXPECT_DOUBLE_EQ(model::KneeAcceleration(knee, 0.5, 0.2, 1.0, 0.5), 0.2);
}

TEST(Crank, CosineMapAndCleatTorque) {
  model::CrankParams crank;
  crank.cleat_stiffness = 10.0;
  crank.cleat_damping = 1.0;
  const auto left = model::EvaluatePedalReference(crank, Side::kLeft, 0.3);
  const auto right = model::EvaluatePedalReference(crank, Side::kRight, 0.3);
  EXPECT_DOUBLE_EQ(left.q_ref_rad, 0.5 + 0.5 * std::cos(0.3));
  EXPECT_DOUBLE_EQ(left.dq_ref_dtheta, -0.5 * std::sin(0.3));
  EXPECT_NEAR(right.q_ref_rad, 0.5 - 0.5 * std::cos(0.3), 1e-15);
  EXPECT_NEAR(right.dq_ref_dtheta, 0.5 * std::sin(0.3), 1e-15);
  EXPECT_DOUBLE_EQ(model::CleatTorque(crank, 1.0, 2.0, 0.5, 1.5), 10.0 * 0.5 + 1.0 * 0.5);
  crank.inertia = 4.0;
  crank.damping = 0.5;
  EXPECT_DOUBLE_EQ(model::CrankAcceleration(crank, 2.0, 3.0), (3.0 - 1.0) / 4.0);
}

class PedalMapDerivative : public ::testing::TestWithParam<model::Kinematics> {};

TEST_P(PedalMapDerivative, MatchesFiniteDifferences) {
  model::CrankParams crank;
  crank.kinematics = GetParam();
  const double h = 1e-6;
  for (const Side side : {Side::kLeft, Side::kRight}) {
    for (double theta = 0.0; theta < 2 * std::numbers::pi; theta += 0.05) {
      const double fd = (model::EvaluatePedalReference(crank, side, theta + h).q_ref_rad -
                         model::EvaluatePedalReference(crank, side, theta - h).q_ref_rad) /
                        (2 * h);
      EXPECT_NEAR(model::EvaluatePedalReference(crank, side, theta).dq_ref_dtheta, fd, 1e-7)
          << "theta = " << theta;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(BothMaps, PedalMapDerivative,
                         ::testing::Values(model::Kinematics::kCosine, model::Kinematics::kPlanar));

TEST(Crank, PlanarMapGivesPlausibleKneeFlexion) {
  model::CrankParams crank;
  crank.kinematics = model::Kinematics::kPlanar;
  double lowest = 10, highest = -10;
  for (double theta = 0.0; theta < 2 * std::numbers::pi; theta += 0.01) {
    const double q = model::EvaluatePedalReference(crank, Side::kLeft, theta).q_ref_rad;
    lowest = std::min(lowest, q);
    highest = std::max(highest, q);
  }
  EXPECT_GT(lowest, 0.2);   // never hyper-extended
  EXPECT_LT(highest, 2.2);  // never folded
  EXPECT_GT(highest - lowest, 0.8);
}

TEST(Crank, PlanarMapOutOfReachIsAnError) {
  model::CrankParams crank;
  crank.kinematics = model::Kinematics::kPlanar;
  crank.planar.thigh_length_m = 0.1;
  crank.planar.shank_length_m = 0.1;
  EXPECT_THROW(model::EvaluatePedalReference(crank, Side::kLeft, 0.0), NumericalError);
}

double Energy(const Scenario& s, const TrajectoryRow& r) {
  double energy = 0.5 * s.crank.inertia * r.crank_omega * r.crank_omega;
  const double q[2] = {r.left_q, r.right_q};
  const double qdot[2] = {r.left_qdot, r.right_qdot};
  for (const Side side : {Side::kLeft, Side::kRight}) {
    const auto i = static_cast<int>(side);
    const double q_ref = model::EvaluatePedalReference(s.crank, side, r.crank_theta).q_ref_rad;
    energy += 0.5 * s.knee.inertia * qdot[i] * qdot[i] +
              0.25 * s.knee.cubic_stiffness * std::pow(q[i], 4) +
              0.5 * s.crank.cleat_stiffness * (q_ref - q[i]) * (q_ref - q[i]);
  }
  return energy;
}

class EnergyConservation : public ::testing::TestWithParam<model::Kinematics> {};

TEST_P(EnergyConservation, UnforcedUndampedSystemKeepsItsEnergy) {
  Scenario s;  // built directly: the file validation (rightly) refuses a = 0
  s.knee = {1.0, 0.0, 1.0};
  s.left_drive_gain = s.right_drive_gain = 0.0;
  s.crank.inertia = 2.0;
  s.crank.damping = 0.0;
  s.crank.cleat_stiffness = 10.0;
  s.crank.cleat_damping = 0.0;
  s.crank.kinematics = GetParam();
  s.initial.left_q_rad = 0.3;
  s.initial.right_qdot_rad_s = -0.4;
  s.initial.crank_omega_rad_s = 3.0;
  s.cosim.t_end_s = 5.0;
  s.cosim.step_s = 1e-2;
  s.cosim.tolerances = {1e-12, 1e-14};
  double e0 = NAN, worst = 0.0, moved = 0.0;
  RunMonolithic(s, [&](std::int64_t step, const TrajectoryRow& row) {
    const double e = Energy(s, row);
    if (step == 0) e0 = e;
    worst = std::max(worst, std::fabs(e - e0));
    moved = std::max(moved, std::fabs(row.crank_theta - s.initial.crank_theta_rad));
  });
  EXPECT_GT(e0, 1.0);
  EXPECT_GT(moved, 1.0);  // the system really moved
  EXPECT_LT(worst / e0, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(BothMaps, EnergyConservation,
                         ::testing::Values(model::Kinematics::kCosine, model::Kinematics::kPlanar));

TEST(EnergyConservation, DampingDissipates) {
  Scenario s;
  s.left_drive_gain = s.right_drive_gain = 0.0;
  s.crank.cleat_stiffness = 10.0;
  s.initial.crank_omega_rad_s = 3.0;
  s.cosim.t_end_s = 2.0;
  double first = 0, last = 0;
  RunMonolithic(s, [&](std::int64_t step, const TrajectoryRow& row) {
    if (step == 0) first = Energy(s, row);
    last = Energy(s, row);
  });
  EXPECT_LT(last, 0.9 * first);
}

}  // namespace
}  // namespace kneecosim
