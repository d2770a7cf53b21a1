#include "left_leg/left_leg.h"

#include <array>

#include "model/knee.h"

namespace kneecosim {

LeftLegParticipant::LeftLegParticipant(const Scenario& scenario)
    : scenario_(scenario),
      plan_(scenario_),
      pedal_(scenario_, plan_, model::Side::kLeft),
      solver_(
          Role::kLeftLeg, 2,
          [this](double t, std::span<const double> y, std::span<double> ydot) {
            ydot[0] = y[1];
            ydot[1] = Acceleration(t, y[0], y[1]);
          },
          scenario_) {}

double LeftLegParticipant::Acceleration(double t, double q, double qdot) const {
  const double drive =
      scenario_.left_drive_gain * model::EvaluateTorqueDrive(scenario_.drive, t).torque;
  return model::KneeAcceleration(scenario_.knee, q, qdot, drive, pedal_.CleatTorque(t, q, qdot));
}

LegState LeftLegParticipant::MakeSample(std::int64_t step, double q, double qdot,
                                        double qddot) const {
  const model::TorqueSample drive =
      model::EvaluateTorqueDrive(scenario_.drive, scenario_.TimeAt(step));
  return LegState{Role::kLeftLeg,
                  step,
                  q,
                  qdot,
                  qddot,
                  scenario_.left_drive_gain * drive.torque,
                  drive.torque,
                  drive.torque_rate};
}

std::vector<Sample> LeftLegParticipant::Initialize(const WaveformStore&) {
  const KneeInitial initial = ResolveKneeInitial(scenario_, model::Side::kLeft);
  std::vector<Sample> samples;
  // History before t = 0: the leg rests in its initial state; T(t_j) at negative t_j.
  for (std::int64_t j = -scenario_.DelaySteps(); j < 0; ++j) {
    samples.emplace_back(MakeSample(j, initial.q_rad, initial.qdot_rad_s, 0.0));
  }
  // q''(0), for the guess of window 0.
  const double u = InitialCleatTorque(scenario_, plan_, model::Side::kLeft, initial);
  const double drive =
      scenario_.left_drive_gain * model::EvaluateTorqueDrive(scenario_.drive, 0.0).torque;
  samples.emplace_back(MakeSample(
      0, initial.q_rad, initial.qdot_rad_s,
      model::KneeAcceleration(scenario_.knee, initial.q_rad, initial.qdot_rad_s, drive, u)));
  return samples;
}

std::vector<SampleKey> LeftLegParticipant::ConvergedInputs(const WindowSpan& span) const {
  return pedal_.ConvergedInputs(span);
}

std::vector<Sample> LeftLegParticipant::Integrate(const WindowInputs& inputs) {
  const WindowSpan& span = inputs.span();
  const LegState& start = inputs.Leg(Role::kLeftLeg, span.first_step);
  pedal_.Bind(inputs);
  const std::array<double, 2> y0 = {start.q_rad, start.qdot_rad_s};
  std::vector<Sample> points;
  points.reserve(static_cast<std::size_t>(span.last_step - span.first_step));
  solver_.Integrate(span, inputs.iteration(), y0,
                    [&](std::int64_t step, std::span<const double> y) {
                      const double qddot = Acceleration(scenario_.TimeAt(step), y[0], y[1]);
                      points.emplace_back(MakeSample(step, y[0], y[1], qddot));
                    });
  return points;
}

}  // namespace kneecosim
