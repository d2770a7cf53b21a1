#include "runtime/monolithic.h"

#include <array>

#include "model/cvode_integrator.h"
#include "model/knee.h"
#include "model/one_step_integrator.h"

namespace kneecosim {

namespace {

/// The coupled system's right-hand side, y = [q_L, q_L', q_R, q_R', theta, theta'].
model::OdeRightHandSide CoupledRightHandSide(const Scenario& scenario) {
  return [&scenario](double t, std::span<const double> y, std::span<double> ydot) {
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
}

std::array<double, 6> CoupledInitialState(const Scenario& scenario) {
  const KneeInitial left = ResolveKneeInitial(scenario, model::Side::kLeft);
  const KneeInitial right = ResolveKneeInitial(scenario, model::Side::kRight);
  return {left.q_rad,
          left.qdot_rad_s,
          right.q_rad,
          right.qdot_rad_s,
          scenario.initial.crank_theta_rad,
          scenario.initial.crank_omega_rad_s};
}

/// Checks the state at `step` and hands its row to the sink.
void EmitRow(const Scenario& scenario, const RowSink& sink, std::int64_t step,
             std::span<const double> y) {
  const double t = scenario.TimeAt(step);
  CheckFiniteState(Role::kLeftLeg, step, t, y.subspan(0, 2));
  CheckFiniteState(Role::kRightLeg, step, t, y.subspan(2, 2));
  CheckFiniteState(Role::kCrank, step, t, y.subspan(4, 2));
  TrajectoryRow row;
  row.t_s = t;
  row.left_q = y[0];
  row.left_qdot = y[1];
  row.left_torque = scenario.left_drive_gain * model::EvaluateTorqueDrive(scenario.drive, t).torque;
  row.right_q = y[2];
  row.right_qdot = y[3];
  row.right_torque = scenario.right_drive_gain *
                     model::EvaluateTorqueDrive(scenario.drive, t - scenario.drive.tau_s).torque;
  row.crank_theta = y[4];
  row.crank_omega = y[5];
  sink(step, row);
}

/// Steps 1 .. N, `advance(step)` returning the state there, with progress and the wall time.
template <class Advance>
SteppingStats StepRows(const Scenario& scenario, const RowSink& sink,
                       const ProgressCallback& progress, std::span<const double> y0,
                       Advance&& advance) {
  const std::int64_t step_count = scenario.StepCount();
  const auto start = std::chrono::steady_clock::now();
  EmitRow(scenario, sink, 0, y0);
  for (std::int64_t step = 1; step <= step_count; ++step) {
    EmitRow(scenario, sink, step, advance(step));
    if (progress && step % 256 == 0) progress({step, -1, 0});
  }
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
  if (progress) progress({step_count, -1, 0});
  return {step_count, elapsed.count()};
}

}  // namespace

SteppingStats RunMonolithic(const Scenario& scenario, const RowSink& sink,
                            const ProgressCallback& progress) {
  model::CvodeIntegrator integrator("monolithic", 6, CoupledRightHandSide(scenario),
                                    scenario.cosim.tolerances);
  const std::array<double, 6> y0 = CoupledInitialState(scenario);
  integrator.Reinitialize(0.0, y0);
  return StepRows(scenario, sink, progress, y0, [&](std::int64_t step) {
    return integrator.AdvanceToInterpolated(scenario.TimeAt(step));
  });
}

SteppingStats RunReference(const Scenario& scenario, const RowSink& sink,
                           const ProgressCallback& progress) {
  model::OneStepIntegrator integrator("reference", 6, CoupledRightHandSide(scenario),
                                      kReferenceTolerances, 0.0, model::ErkMethod::kFehlberg8);
  std::array<double, 6> y = CoupledInitialState(scenario);
  std::array<double, 1> t_next{};
  return StepRows(scenario, sink, progress, y, [&](std::int64_t step) {
    // One run per macro interval: every row is a step's end, never an interpolation.
    t_next[0] = scenario.TimeAt(step);
    integrator.Run(scenario.TimeAt(step - 1), y, t_next, model::StepPlan::kChoose,
                   scenario.cosim.step_s, [&](std::size_t, std::span<const double> end) {
                     std::copy(end.begin(), end.end(), y.begin());
                   });
    return std::span<const double>(y);
  });
}

}  // namespace kneecosim
