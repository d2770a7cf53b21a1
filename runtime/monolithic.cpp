#include "runtime/monolithic.h"

#include <array>

#include "model/cvode_integrator.h"
#include "model/knee.h"

namespace kneecosim {

SteppingStats RunMonolithic(const Scenario& scenario, const RowSink& sink,
                            const ProgressCallback& progress) {
  const auto rhs = [&scenario](double t, std::span<const double> y, std::span<double> ydot) {
    double reaction = 0.0;
    std::array<double, 2> u{};
    for (const model::Side side : {model::Side::kLeft, model::Side::kRight}) {
      const auto i = static_cast<std::size_t>(side);
      const model::PedalReference pedal = model::EvaluatePedalReference(scenario.crank, side, y[4]);
      u[i] = model::CleatTorque(scenario.crank, pedal.q_ref_rad, pedal.dq_ref_dtheta * y[5],
                                y[2 * i], y[2 * i + 1]);
      reaction -= u[i] * pedal.dq_ref_dtheta;
    }
    const double left_drive =
        scenario.left_drive_gain * model::EvaluateTorqueDrive(scenario.drive, t).torque;
    const double right_drive =
        scenario.right_drive_gain *
        model::EvaluateTorqueDrive(scenario.drive, t - scenario.drive.tau_s).torque;
    ydot[0] = y[1];
    ydot[1] = model::KneeAcceleration(scenario.knee, y[0], y[1], left_drive, u[0]);
    ydot[2] = y[3];
    ydot[3] = model::KneeAcceleration(scenario.knee, y[2], y[3], right_drive, u[1]);
    ydot[4] = y[5];
    ydot[5] = model::CrankAcceleration(scenario.crank, y[5], reaction);
  };
  model::CvodeIntegrator integrator("monolithic", 6, rhs, scenario.cosim.tolerances);
  const KneeInitial left = ResolveKneeInitial(scenario, model::Side::kLeft);
  const KneeInitial right = ResolveKneeInitial(scenario, model::Side::kRight);
  const std::array<double, 6> y0 = {left.q_rad,
                                    left.qdot_rad_s,
                                    right.q_rad,
                                    right.qdot_rad_s,
                                    scenario.initial.crank_theta_rad,
                                    scenario.initial.crank_omega_rad_s};
  integrator.Reinitialize(0.0, y0);

  const auto emit = [&](std::int64_t step, std::span<const double> y) {
    const double t = scenario.TimeAt(step);
    CheckFiniteState(Role::kLeftLeg, step, t, y.subspan(0, 2));
    CheckFiniteState(Role::kRightLeg, step, t, y.subspan(2, 2));
    CheckFiniteState(Role::kCrank, step, t, y.subspan(4, 2));
    TrajectoryRow row;
    row.t_s = t;
    row.left_q = y[0];
    row.left_qdot = y[1];
    row.left_torque =
        scenario.left_drive_gain * model::EvaluateTorqueDrive(scenario.drive, t).torque;
    row.right_q = y[2];
    row.right_qdot = y[3];
    row.right_torque = scenario.right_drive_gain *
                       model::EvaluateTorqueDrive(scenario.drive, t - scenario.drive.tau_s).torque;
    row.crank_theta = y[4];
    row.crank_omega = y[5];
    sink(step, row);
  };

  const std::int64_t step_count = scenario.StepCount();
  const auto start = std::chrono::steady_clock::now();
  emit(0, y0);
  for (std::int64_t step = 1; step <= step_count; ++step) {
    emit(step, integrator.AdvanceToInterpolated(scenario.TimeAt(step)));
    if (progress && step % 256 == 0) progress({step, -1, 0});
  }
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
  if (progress) progress({step_count, -1, 0});
  return {step_count, elapsed.count()};
}

}  // namespace kneecosim
