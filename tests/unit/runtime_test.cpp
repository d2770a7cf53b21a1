// Runtime pieces: the Hermite interpolant, the (role, step) input store, and the trajectory
// assembler that turns samples arriving in any order into rows in step order.

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "model/errors.h"
#include "right_leg/right_leg.h"
#include "runtime/input_store.h"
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

TEST(InputStore, MatchesByRoleAndStepAndKeepsFirst) {
  InputStore store;
  EXPECT_TRUE(store.Insert(LegState{Role::kLeftLeg, 3, 1.0}));
  EXPECT_FALSE(store.Insert(LegState{Role::kLeftLeg, 3, 2.0}));
  EXPECT_TRUE(store.Insert(LegState{Role::kRightLeg, 3, 5.0}));
  EXPECT_TRUE(store.Insert(CrankState{3, 7.0}));
  EXPECT_EQ(store.Leg(Role::kLeftLeg, 3).q_rad, 1.0);
  EXPECT_EQ(store.Leg(Role::kRightLeg, 3).q_rad, 5.0);
  EXPECT_EQ(store.Crank(3).theta_rad, 7.0);
  EXPECT_THROW(store.Leg(Role::kLeftLeg, 4), ProtocolError);
  const std::vector<InputKey> keys = {{Role::kLeftLeg, 3}, {Role::kCrank, 4}};
  ASSERT_TRUE(store.FirstMissing(keys).has_value());
  EXPECT_EQ(DescribeKey(*store.FirstMissing(keys)), "crank step 4");
  store.DiscardBefore(4);
  EXPECT_EQ(store.size(), 0u);
}

TEST(TrajectoryAssembler, RowsInStepOrderWhateverTheArrivalOrder) {
  Scenario scenario;
  std::vector<Sample> samples;
  for (std::int64_t k = -3; k < 50; ++k) {
    samples.emplace_back(LegState{Role::kLeftLeg, k, 1.0 * k});
    if (k >= 0) {
      samples.emplace_back(LegState{Role::kRightLeg, k, 2.0 * k});
      samples.emplace_back(CrankState{k, 3.0 * k});
    }
  }
  std::mt19937 shuffle_rng(12345);  // seeded: the test is repeatable
  std::shuffle(samples.begin(), samples.end(), shuffle_rng);
  std::vector<std::int64_t> order;
  TrajectoryAssembler assembler(scenario, [&](std::int64_t step, const TrajectoryRow& row) {
    EXPECT_EQ(row.left_q, 1.0 * step);
    EXPECT_EQ(row.right_q, 2.0 * step);
    EXPECT_EQ(row.crank_theta, 3.0 * step);
    EXPECT_EQ(row.t_s, scenario.TimeAt(step));
    order.push_back(step);
  });
  for (const Sample& sample : samples) assembler.Add(sample);
  ASSERT_EQ(order.size(), 50u);
  for (std::size_t i = 0; i < order.size(); ++i) EXPECT_EQ(order[i], static_cast<std::int64_t>(i));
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
