#include "right_leg/right_leg.h"

#include <array>

#include "model/knee.h"

namespace kneecosim {

HermiteValue CubicHermite(double t0, double h, double p0, double m0, double p1, double m1,
                          double t) {
  const double s = (t - t0) / h;
  const double s2 = s * s;
  const double s3 = s2 * s;
  const double value = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * h * m0 +
                       (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * h * m1;
  const double rate = ((6 * s2 - 6 * s) * p0 + (-6 * s2 + 6 * s) * p1) / h +
                      (3 * s2 - 4 * s + 1) * m0 + (3 * s2 - 2 * s) * m1;
  return {value, rate};
}

RightLegParticipant::RightLegParticipant(const Scenario& scenario)
    : scenario_(scenario),
      delay_steps_(scenario.DelaySteps()),
      pedal_(scenario_, model::Side::kRight),
      integrator_(
          "right_leg", 2,
          [this](double t, std::span<const double> y, std::span<double> ydot) {
            const double kink =
                CubicHermite(scenario_.TimeAt(delayed_start_.step), scenario_.cosim.step_s,
                             delayed_start_.kink_torque, delayed_start_.kink_torque_rate,
                             delayed_end_.kink_torque, delayed_end_.kink_torque_rate,
                             t - scenario_.drive.tau_s)
                    .value;
            ydot[0] = y[1];
            ydot[1] = model::KneeAcceleration(scenario_.knee, y[0], y[1],
                                              scenario_.right_drive_gain * kink,
                                              pedal_.CleatTorque(t, y[0], y[1]));
          },
          scenario.cosim.tolerances) {}

LegState RightLegParticipant::MakeSample(std::int64_t step, double q, double qdot,
                                         const LegState& delayed) const {
  // At a grid point t_j - tau falls on the left leg's sample j - m: no interpolation needed.
  return LegState{Role::kRightLeg,
                  step,
                  q,
                  qdot,
                  scenario_.right_drive_gain * delayed.kink_torque,
                  delayed.kink_torque,
                  delayed.kink_torque_rate};
}

std::vector<InputKey> RightLegParticipant::InitialInputs() const {
  return {{Role::kLeftLeg, -delay_steps_}};
}

std::vector<Sample> RightLegParticipant::Initialize(const InputStore& inputs) {
  const KneeInitial initial = ResolveKneeInitial(scenario_, model::Side::kRight);
  const std::array<double, 2> y0 = {initial.q_rad, initial.qdot_rad_s};
  integrator_.Reinitialize(0.0, y0);
  return {
      MakeSample(0, initial.q_rad, initial.qdot_rad_s, inputs.Leg(Role::kLeftLeg, -delay_steps_))};
}

std::vector<InputKey> RightLegParticipant::RequiredInputs(std::int64_t step) const {
  std::vector<InputKey> keys = {{Role::kLeftLeg, step - delay_steps_},
                                {Role::kLeftLeg, step - delay_steps_ + 1}};
  for (const InputKey& key : pedal_.RequiredInputs(step)) keys.push_back(key);
  return keys;
}

std::vector<Sample> RightLegParticipant::Step(std::int64_t step, const InputStore& inputs) {
  delayed_start_ = inputs.Leg(Role::kLeftLeg, step - delay_steps_);
  delayed_end_ = inputs.Leg(Role::kLeftLeg, step - delay_steps_ + 1);
  pedal_.Hold(step, inputs);
  const auto y = AdvanceMacroStep(integrator_, scenario_, role(), step);
  return {MakeSample(step + 1, y[0], y[1], delayed_end_)};
}

}  // namespace kneecosim
