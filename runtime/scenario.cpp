#include "runtime/scenario.h"

#include <cmath>

namespace kneecosim {

std::int64_t Scenario::StepCount() const {
  return static_cast<std::int64_t>(std::llround(cosim.t_end_s / cosim.step_s));
}

std::int64_t Scenario::DelaySteps() const {
  return static_cast<std::int64_t>(std::llround(drive.tau_s / cosim.step_s));
}

const char* CosimSchemeName(CosimScheme scheme) {
  return scheme == CosimScheme::kJacobi ? "jacobi" : "waveform";
}

std::int64_t Scenario::CheckpointSteps() const {
  if (cosim.checkpoint_every > 0) return cosim.checkpoint_every;
  return cosim.scheme == CosimScheme::kJacobi ? DelaySteps() : WindowSteps();
}

std::int64_t Scenario::WindowSteps() const {
  if (cosim.scheme == CosimScheme::kJacobi) return 1;
  return cosim.window_steps > 0 ? cosim.window_steps : DelaySteps();
}

int Scenario::MaxIterations() const {
  return cosim.scheme == CosimScheme::kJacobi ? 1 : cosim.max_iterations;
}

std::int64_t Scenario::WindowCount() const {
  const std::int64_t w = WindowSteps();
  return (StepCount() + w - 1) / w;
}

KneeInitial ResolveKneeInitial(const Scenario& scenario, model::Side side) {
  const InitialState& initial = scenario.initial;
  const bool left = side == model::Side::kLeft;
  const model::PedalReference pedal =
      model::EvaluatePedalReference(scenario.crank, side, initial.crank_theta_rad);
  const bool q_from_pedals = left ? initial.left_from_pedals : initial.right_from_pedals;
  const bool qdot_from_pedals =
      left ? initial.left_qdot_from_pedals : initial.right_qdot_from_pedals;
  return {q_from_pedals ? pedal.q_ref_rad : (left ? initial.left_q_rad : initial.right_q_rad),
          qdot_from_pedals ? pedal.dq_ref_dtheta * initial.crank_omega_rad_s
                           : (left ? initial.left_qdot_rad_s : initial.right_qdot_rad_s)};
}

}  // namespace kneecosim
