#include "crank/crank_participant.h"

#include <array>

namespace kneecosim {

template <class KneeAt>
double CrankParticipant::Acceleration(double theta, double omega, const KneeAt& knee) const {
  double reaction = 0.0;
  if (knees_.read()) {
    for (const model::Side side : {model::Side::kLeft, model::Side::kRight}) {
      const auto i = static_cast<std::size_t>(side);
      const model::PedalReference pedal =
          model::EvaluatePedalReference(scenario_.crank, side, theta);
      const auto [q, qdot] = knee(i);
      const double u = model::CleatTorque(scenario_.crank, pedal.q_ref_rad,
                                          pedal.dq_ref_dtheta * omega, q, qdot);
      reaction -= u * pedal.dq_ref_dtheta;
    }
  }
  return model::CrankAcceleration(scenario_.crank, omega, reaction);
}

CrankParticipant::CrankParticipant(const Scenario& scenario)
    : scenario_(scenario),
      plan_(scenario_),
      knees_(scenario_, plan_),
      solver_(
          Role::kCrank, 2,
          [this](double t, std::span<const double> y, std::span<double> ydot) {
            ydot[0] = y[1];
            ydot[1] = Acceleration(y[0], y[1], [&](std::size_t i) { return knees_.Knee(i, t); });
          },
          scenario_) {}

CrankState CrankParticipant::MakeSample(std::int64_t step, double theta, double omega,
                                        double alpha) const {
  CrankState sample{step, theta, omega, alpha, {}, {}};
  for (const model::Side side : {model::Side::kLeft, model::Side::kRight}) {
    const auto i = static_cast<std::size_t>(side);
    const model::PedalReference pedal = model::EvaluatePedalReference(scenario_.crank, side, theta);
    sample.q_ref_rad[i] = pedal.q_ref_rad;
    sample.q_ref_rate_rad_s[i] = pedal.dq_ref_dtheta * omega;
  }
  return sample;
}

std::vector<Sample> CrankParticipant::Initialize(const WaveformStore&) {
  const double theta = scenario_.initial.crank_theta_rad;
  const double omega = scenario_.initial.crank_omega_rad_s;
  // theta''(0), for the guess of window 0: the knees' initial states are the scenario's.
  const std::array<KneeInitial, 2> knees = {ResolveKneeInitial(scenario_, model::Side::kLeft),
                                            ResolveKneeInitial(scenario_, model::Side::kRight)};
  const double alpha = Acceleration(theta, omega, [&](std::size_t i) {
    return std::pair{knees[i].q_rad, knees[i].qdot_rad_s};
  });
  return {MakeSample(0, theta, omega, alpha)};
}

std::vector<SampleKey> CrankParticipant::ConvergedInputs(const WindowSpan& span) const {
  return knees_.ConvergedInputs(span);
}

std::vector<Sample> CrankParticipant::Integrate(const WindowInputs& inputs) {
  const WindowSpan& span = inputs.span();
  const CrankState& start = inputs.Crank(span.first_step);
  knees_.Bind(inputs);
  const std::array<double, 2> y0 = {start.theta_rad, start.omega_rad_s};
  std::vector<Sample> points;
  points.reserve(static_cast<std::size_t>(span.last_step - span.first_step));
  solver_.Integrate(
      span, inputs.iteration(), y0, [&](std::int64_t step, std::span<const double> y) {
        const double t = scenario_.TimeAt(step);
        const double alpha =
            Acceleration(y[0], y[1], [&](std::size_t i) { return knees_.Knee(i, t); });
        points.emplace_back(MakeSample(step, y[0], y[1], alpha));
      });
  return points;
}

}  // namespace kneecosim
