#include "runtime/participant.h"

#include <array>
#include <cmath>

#include "fmt/format.h"
#include "model/errors.h"

namespace kneecosim {

void CheckFiniteState(Role role, std::int64_t step, double t_s, std::span<const double> state) {
  for (std::size_t i = 0; i < state.size(); ++i) {
    if (!std::isfinite(state[i])) {
      throw NumericalError(fmt::format("{}: state[{}] = {} at step {} (t = {} s) is not finite",
                                       RoleName(role), i, state[i], step, t_s));
    }
  }
}

std::span<const double> AdvanceMacroStep(model::CvodeIntegrator& integrator,
                                         const Scenario& scenario, Role role, std::int64_t step) {
  const std::array<double, 2> y0 = {integrator.state()[0], integrator.state()[1]};
  integrator.Reinitialize(scenario.TimeAt(step), y0);
  const auto y = integrator.AdvanceTo(scenario.TimeAt(step + 1));
  CheckFiniteState(role, step + 1, scenario.TimeAt(step + 1), y);
  return y;
}

PedalCoupling::PedalCoupling(const Scenario& scenario, model::Side side)
    : scenario_(scenario), side_(static_cast<std::size_t>(side)) {}

std::vector<InputKey> PedalCoupling::RequiredInputs(std::int64_t step) const {
  std::vector<InputKey> keys = {{Role::kCrank, step}};
  if (scenario_.cosim.extrapolation_order == 1 && step > 0)
    keys.push_back({Role::kCrank, step - 1});
  return keys;
}

void PedalCoupling::Hold(std::int64_t step, const InputStore& inputs) {
  const CrankState& now = inputs.Crank(step);
  order_ = step > 0 ? scenario_.cosim.extrapolation_order : 0;
  const CrankState& previous = order_ == 1 ? inputs.Crank(step - 1) : now;
  q_ref_now_ = now.q_ref_rad[side_];
  q_ref_rate_now_ = now.q_ref_rate_rad_s[side_];
  q_ref_previous_ = previous.q_ref_rad[side_];
  q_ref_rate_previous_ = previous.q_ref_rate_rad_s[side_];
  step_start_s_ = scenario_.TimeAt(step);
}

double PedalCoupling::CleatTorque(double t, double q, double qdot) const {
  const double h = scenario_.cosim.step_s;
  const double q_ref = CouplingSignal(order_, q_ref_now_, q_ref_previous_, t, step_start_s_, h);
  const double q_ref_rate =
      CouplingSignal(order_, q_ref_rate_now_, q_ref_rate_previous_, t, step_start_s_, h);
  return model::CleatTorque(scenario_.crank, q_ref, q_ref_rate, q, qdot);
}

}  // namespace kneecosim
