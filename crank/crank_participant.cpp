#include "crank/crank_participant.h"

#include <array>

namespace kneecosim {

CrankParticipant::CrankParticipant(const Scenario& scenario)
    : scenario_(scenario),
      integrator_(
          "crank", 2,
          [this](double t, std::span<const double> y, std::span<double> ydot) {
            const double h = scenario_.cosim.step_s;
            double reaction = 0.0;
            for (const model::Side side : {model::Side::kLeft, model::Side::kRight}) {
              const auto i = static_cast<std::size_t>(side);
              const model::PedalReference pedal =
                  model::EvaluatePedalReference(scenario_.crank, side, y[0]);
              const double q =
                  CouplingSignal(order_, knee_q_[i][0], knee_q_[i][1], t, step_start_s_, h);
              const double qdot =
                  CouplingSignal(order_, knee_qdot_[i][0], knee_qdot_[i][1], t, step_start_s_, h);
              const double u = model::CleatTorque(scenario_.crank, pedal.q_ref_rad,
                                                  pedal.dq_ref_dtheta * y[1], q, qdot);
              reaction -= u * pedal.dq_ref_dtheta;
            }
            ydot[0] = y[1];
            ydot[1] = model::CrankAcceleration(scenario_.crank, y[1], reaction);
          },
          scenario.cosim.tolerances) {}

CrankState CrankParticipant::MakeSample(std::int64_t step, double theta, double omega) const {
  CrankState sample{step, theta, omega, {}, {}};
  for (const model::Side side : {model::Side::kLeft, model::Side::kRight}) {
    const auto i = static_cast<std::size_t>(side);
    const model::PedalReference pedal = model::EvaluatePedalReference(scenario_.crank, side, theta);
    sample.q_ref_rad[i] = pedal.q_ref_rad;
    sample.q_ref_rate_rad_s[i] = pedal.dq_ref_dtheta * omega;
  }
  return sample;
}

std::vector<Sample> CrankParticipant::Initialize(const InputStore&) {
  const std::array<double, 2> y0 = {scenario_.initial.crank_theta_rad,
                                    scenario_.initial.crank_omega_rad_s};
  integrator_.Reinitialize(0.0, y0);
  return {MakeSample(0, y0[0], y0[1])};
}

std::vector<InputKey> CrankParticipant::RequiredInputs(std::int64_t step) const {
  std::vector<InputKey> keys = {{Role::kLeftLeg, step}, {Role::kRightLeg, step}};
  if (scenario_.cosim.extrapolation_order == 1 && step > 0) {
    keys.push_back({Role::kLeftLeg, step - 1});
    keys.push_back({Role::kRightLeg, step - 1});
  }
  return keys;
}

std::vector<Sample> CrankParticipant::Step(std::int64_t step, const InputStore& inputs) {
  order_ = step > 0 ? scenario_.cosim.extrapolation_order : 0;
  for (const Role role : {Role::kLeftLeg, Role::kRightLeg}) {
    const auto i = static_cast<std::size_t>(role);  // kLeftLeg = Side::kLeft, kRightLeg = kRight
    const LegState& now = inputs.Leg(role, step);
    const LegState& previous = order_ == 1 ? inputs.Leg(role, step - 1) : now;
    knee_q_[i] = {now.q_rad, previous.q_rad};
    knee_qdot_[i] = {now.qdot_rad_s, previous.qdot_rad_s};
  }
  step_start_s_ = scenario_.TimeAt(step);
  const auto y = AdvanceMacroStep(integrator_, scenario_, role(), step);
  return {MakeSample(step + 1, y[0], y[1])};
}

}  // namespace kneecosim
