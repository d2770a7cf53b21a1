#pragma once
/// @file
/// Right leg (hamstrings flexion):  J q_R'' + a q_R' + b q_R^3 = c_R T_L(t - tau, x) + u_R
/// The tau-delayed drive is the cubic Hermite interpolant of the left leg's published samples
/// (T, dT/dt) at t_{k-m} and t_{k-m+1}, m = tau/h: over [t_k, t_k+1], t - tau spans exactly that
/// interval, so the right leg never waits for the left leg's current step.

#include "model/cvode_integrator.h"
#include "runtime/participant.h"

namespace kneecosim {

/// Cubic Hermite interpolation on [t0, t0 + h] of values p0, p1 with slopes m0, m1; returns the
/// value and its derivative at t.
struct HermiteValue {
  double value;
  double rate;
};
HermiteValue CubicHermite(double t0, double h, double p0, double m0, double p1, double m1,
                          double t);

class RightLegParticipant final : public Participant {
 public:
  explicit RightLegParticipant(const Scenario& scenario);
  Role role() const override { return Role::kRightLeg; }
  std::vector<InputKey> InitialInputs() const override;
  std::vector<Sample> Initialize(const InputStore& inputs) override;
  std::vector<InputKey> RequiredInputs(std::int64_t step) const override;
  std::vector<Sample> Step(std::int64_t step, const InputStore& inputs) override;

 private:
  LegState MakeSample(std::int64_t step, double q, double qdot, const LegState& delayed) const;

  Scenario scenario_;
  std::int64_t delay_steps_;
  // Inputs of the step being integrated, read by the right-hand side.
  PedalCoupling pedal_;
  LegState delayed_start_, delayed_end_;
  model::CvodeIntegrator integrator_;
};

}  // namespace kneecosim
