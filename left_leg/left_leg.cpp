#include "left_leg/left_leg.h"

#include <array>

#include "model/knee.h"

namespace kneecosim {

LeftLegParticipant::LeftLegParticipant(const Scenario& scenario)
    : scenario_(scenario),
      integrator_(
          "left_leg", 2,
          [this](double t, std::span<const double> y, std::span<double> ydot) {
            const double h = scenario_.cosim.step_s;
            const double q_ref =
                CouplingSignal(order_, q_ref_now_, q_ref_previous_, t, step_start_s_, h);
            const double q_ref_rate =
                CouplingSignal(order_, q_ref_rate_now_, q_ref_rate_previous_, t, step_start_s_, h);
            const double u = model::CleatTorque(scenario_.crank, q_ref, q_ref_rate, y[0], y[1]);
            const double drive =
                scenario_.left_drive_gain * model::EvaluateTorqueDrive(scenario_.drive, t).torque;
            ydot[0] = y[1];
            ydot[1] = model::KneeAcceleration(scenario_.knee, y[0], y[1], drive, u);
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
  std::vector<InputKey> keys = {{Role::kCrank, step}};
  if (scenario_.cosim.extrapolation_order == 1 && step > 0)
    keys.push_back({Role::kCrank, step - 1});
  return keys;
}

std::vector<Sample> LeftLegParticipant::Step(std::int64_t step, const InputStore& inputs) {
  const CrankState& now = inputs.Crank(step);
  order_ = step > 0 ? scenario_.cosim.extrapolation_order : 0;
  const CrankState& prev = order_ == 1 ? inputs.Crank(step - 1) : now;
  q_ref_now_ = now.q_ref_rad[0];
  q_ref_rate_now_ = now.q_ref_rate_rad_s[0];
  q_ref_previous_ = prev.q_ref_rad[0];
  q_ref_rate_previous_ = prev.q_ref_rate_rad_s[0];
  step_start_s_ = scenario_.TimeAt(step);

  const std::array<double, 2> y0 = {integrator_.state()[0], integrator_.state()[1]};
  integrator_.Reinitialize(step_start_s_, y0);
  const auto y = integrator_.AdvanceTo(scenario_.TimeAt(step + 1));
  CheckFiniteState(role(), step + 1, scenario_.TimeAt(step + 1), y);
  return {MakeSample(step + 1, y[0], y[1])};
}

}  // namespace kneecosim
