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
      integrator_(
          "right_leg", 2,
          [this](double t, std::span<const double> y, std::span<double> ydot) {
            const double h = scenario_.cosim.step_s;
            const double q_ref =
                CouplingSignal(order_, q_ref_now_, q_ref_previous_, t, step_start_s_, h);
            const double q_ref_rate =
                CouplingSignal(order_, q_ref_rate_now_, q_ref_rate_previous_, t, step_start_s_, h);
            const double u = model::CleatTorque(scenario_.crank, q_ref, q_ref_rate, y[0], y[1]);
            const double delayed_start_s = scenario_.TimeAt(delayed_start_.step);
            const double kink =
                CubicHermite(delayed_start_s, h, delayed_start_.kink_torque,
                             delayed_start_.kink_torque_rate, delayed_end_.kink_torque,
                             delayed_end_.kink_torque_rate, t - scenario_.drive.tau_s)
                    .value;
            ydot[0] = y[1];
            ydot[1] = model::KneeAcceleration(scenario_.knee, y[0], y[1],
                                              scenario_.right_drive_gain * kink, u);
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
                                {Role::kLeftLeg, step - delay_steps_ + 1},
                                {Role::kCrank, step}};
  if (scenario_.cosim.extrapolation_order == 1 && step > 0)
    keys.push_back({Role::kCrank, step - 1});
  return keys;
}

std::vector<Sample> RightLegParticipant::Step(std::int64_t step, const InputStore& inputs) {
  delayed_start_ = inputs.Leg(Role::kLeftLeg, step - delay_steps_);
  delayed_end_ = inputs.Leg(Role::kLeftLeg, step - delay_steps_ + 1);
  const CrankState& now = inputs.Crank(step);
  order_ = step > 0 ? scenario_.cosim.extrapolation_order : 0;
  const CrankState& previous = order_ == 1 ? inputs.Crank(step - 1) : now;
  const auto right = static_cast<std::size_t>(model::Side::kRight);
  q_ref_now_ = now.q_ref_rad[right];
  q_ref_rate_now_ = now.q_ref_rate_rad_s[right];
  q_ref_previous_ = previous.q_ref_rad[right];
  q_ref_rate_previous_ = previous.q_ref_rate_rad_s[right];
  step_start_s_ = scenario_.TimeAt(step);

  const std::array<double, 2> y0 = {integrator_.state()[0], integrator_.state()[1]};
  integrator_.Reinitialize(step_start_s_, y0);
  const auto y = integrator_.AdvanceTo(scenario_.TimeAt(step + 1));
  CheckFiniteState(role(), step + 1, scenario_.TimeAt(step + 1), y);
  return {MakeSample(step + 1, y[0], y[1], delayed_end_)};
}

}  // namespace kneecosim
