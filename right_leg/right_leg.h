#pragma once
/// @file
/// Right leg (hamstrings flexion):  J q_R'' + a q_R' + b q_R^3 = c_R T_L(t - tau, x) + u_R
/// The tau-delayed drive is the cubic Hermite interpolant of the left leg's published samples
/// (T, dT/dt) at t_{j-m} and t_{j-m+1}, m = tau/h, over each macro interval [t_j, t_j+1]. With
/// a window of W <= m steps every sample it reads is in an earlier, converged window: the link is
/// never iterated and the right leg never waits for the left leg's current window.

#include "runtime/participant.h"
#include "runtime/window_solver.h"

namespace kneecosim {

class RightLegParticipant final : public Participant {
 public:
  explicit RightLegParticipant(const Scenario& scenario);
  Role role() const override { return Role::kRightLeg; }
  std::vector<SampleKey> InitialInputs() const override;
  std::vector<Sample> Initialize(const WaveformStore& inputs) override;
  std::vector<SampleKey> ConvergedInputs(const WindowSpan& span) const override;
  std::vector<Sample> Integrate(const WindowInputs& inputs) override;

 private:
  /// c_R T_L(t - tau) from the left leg's samples bound for the iteration.
  double DelayedKink(double t) const;
  LegState MakeSample(std::int64_t step, double q, double qdot, double qddot,
                      const std::array<double, 2>& delayed) const;

  Scenario scenario_;
  CouplingPlan plan_;
  std::int64_t delay_steps_;
  // Inputs of the iteration being integrated, read by the right-hand side.
  PedalCoupling pedal_;
  WindowSpan span_;
  std::vector<std::array<double, 2>> delayed_;  ///< left T, dT/dt at steps first - m .. last - m
  WindowSolver solver_;
};

}  // namespace kneecosim
