#include "left_leg/left_leg.h"

#include <array>

#include "model/knee.h"

namespace kneecosim {

LeftLegParticipant::LeftLegParticipant(const Scenario& scenario)
    : scenario_(scenario),
      pedal_(scenario_, model::Side::kLeft),
      integrator_(
          "left_leg", 2,
          [this](double t, std::span<const double> y, std::span<double> ydot) {
            const double drive =
                scenario_.left_drive_gain * model::EvaluateTorqueDrive(scenario_.drive, t).torque;
            ydot[0] = y[1];
            ydot[1] = model::KneeAcceleration(scenario_.knee, y[0], y[1], drive,
                                              pedal_.CleatTorque(t, y[0], y[1]));
          },
          scenario.cosim.tolerances) {}

LegState LeftLegParticipant::MakeSample(std::int64_t step, double q, double qdot) const {
  const model::TorqueSample drive =
      model::EvaluateTorqueDrive(scenario_.drive, scenario_.TimeAt(step));
  return LegState{
      Role::kLeftLeg,   step, q, qdot, scenario_.left_drive_gain * drive.torque, drive.torque,
      drive.torque_rate};
}

std::vector<Sample> LeftLegParticipant::Initialize(const InputStore&) {
  const KneeInitial initial = ResolveKneeInitial(scenario_, model::Side::kLeft);
  const std::array<double, 2> y0 = {initial.q_rad, initial.qdot_rad_s};
  integrator_.Reinitialize(0.0, y0);
  std::vector<Sample> samples;
  // History before t = 0: the leg rests in its initial state; T(t_j) at negative t_j.
  for (std::int64_t j = -scenario_.DelaySteps(); j <= 0; ++j) {
    samples.emplace_back(MakeSample(j, initial.q_rad, initial.qdot_rad_s));
  }
  return samples;
}

std::vector<InputKey> LeftLegParticipant::RequiredInputs(std::int64_t step) const {
  return pedal_.RequiredInputs(step);
}

std::vector<Sample> LeftLegParticipant::Step(std::int64_t step, const InputStore& inputs) {
  pedal_.Hold(step, inputs);
  const auto y = AdvanceMacroStep(integrator_, scenario_, role(), step);
  return {MakeSample(step + 1, y[0], y[1])};
}

}  // namespace kneecosim
