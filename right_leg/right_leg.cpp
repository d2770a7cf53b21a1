#include "right_leg/right_leg.h"

#include <array>

#include "model/knee.h"

namespace kneecosim {

RightLegParticipant::RightLegParticipant(const Scenario& scenario)
    : scenario_(scenario),
      plan_(scenario_),
      delay_steps_(scenario.DelaySteps()),
      pedal_(scenario_, plan_, model::Side::kRight),
      solver_(
          Role::kRightLeg, 2,
          [this](double t, std::span<const double> y, std::span<double> ydot) {
            ydot[0] = y[1];
            ydot[1] = model::KneeAcceleration(scenario_.knee, y[0], y[1],
                                              scenario_.right_drive_gain * DelayedKink(t),
                                              pedal_.CleatTorque(t, y[0], y[1]));
          },
          scenario_) {}

double RightLegParticipant::DelayedKink(double t) const {
  const std::int64_t j = IntervalOf(scenario_, span_, t);
  const auto& start = delayed_[static_cast<std::size_t>(j - span_.first_step)];
  const auto& end = delayed_[static_cast<std::size_t>(j - span_.first_step + 1)];
  return CubicHermite(scenario_.TimeAt(j - delay_steps_), scenario_.cosim.step_s, start[0],
                      start[1], end[0], end[1], t - scenario_.drive.tau_s)
      .value;
}

LegState RightLegParticipant::MakeSample(std::int64_t step, double q, double qdot, double qddot,
                                         const std::array<double, 2>& delayed) const {
  // At a grid point t_j - tau falls on the left leg's sample j - m: no interpolation needed.
  return LegState{
      Role::kRightLeg, step,      q, qdot, qddot, scenario_.right_drive_gain * delayed[0],
      delayed[0],      delayed[1]};
}

std::vector<SampleKey> RightLegParticipant::InitialInputs() const {
  return {{Role::kLeftLeg, -delay_steps_}};
}

std::vector<Sample> RightLegParticipant::Initialize(const WaveformStore& inputs) {
  const KneeInitial initial = ResolveKneeInitial(scenario_, model::Side::kRight);
  const Sample* history = inputs.Converged(Role::kLeftLeg, -delay_steps_);
  if (history == nullptr) throw ProtocolError("right_leg: missing left_leg history sample");
  const LegState& left = std::get<LegState>(*history);
  const double u = InitialCleatTorque(scenario_, plan_, model::Side::kRight, initial);
  const double qddot = model::KneeAcceleration(scenario_.knee, initial.q_rad, initial.qdot_rad_s,
                                               scenario_.right_drive_gain * left.kink_torque, u);
  return {MakeSample(0, initial.q_rad, initial.qdot_rad_s, qddot,
                     {left.kink_torque, left.kink_torque_rate})};
}

std::vector<SampleKey> RightLegParticipant::ConvergedInputs(const WindowSpan& span) const {
  // The newest left sample read from a converged window: with W <= m all of them are.
  std::vector<SampleKey> keys = {
      {Role::kLeftLeg, std::min(span.first_step, span.last_step - delay_steps_)}};
  for (const SampleKey& key : pedal_.ConvergedInputs(span)) keys.push_back(key);
  return keys;
}

std::vector<Sample> RightLegParticipant::Integrate(const WindowInputs& inputs) {
  span_ = inputs.span();
  const LegState& start = inputs.Leg(Role::kRightLeg, span_.first_step);
  pedal_.Bind(inputs);
  delayed_.clear();
  for (std::int64_t j = span_.first_step; j <= span_.last_step; ++j) {
    const LegState& left = inputs.Leg(Role::kLeftLeg, j - delay_steps_);
    delayed_.push_back({left.kink_torque, left.kink_torque_rate});
  }
  const std::array<double, 2> y0 = {start.q_rad, start.qdot_rad_s};
  std::vector<Sample> points;
  points.reserve(static_cast<std::size_t>(span_.last_step - span_.first_step));
  solver_.Integrate(
      span_, inputs.iteration(), y0, [&](std::int64_t step, std::span<const double> y) {
        const double t = scenario_.TimeAt(step);
        const auto& delayed = delayed_[static_cast<std::size_t>(step - span_.first_step)];
        const double qddot = model::KneeAcceleration(scenario_.knee, y[0], y[1],
                                                     scenario_.right_drive_gain * delayed[0],
                                                     pedal_.CleatTorque(t, y[0], y[1]));
        points.emplace_back(MakeSample(step, y[0], y[1], qddot, delayed));
      });
  return points;
}

}  // namespace kneecosim
