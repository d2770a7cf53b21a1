#include "runtime/participant.h"

#include <algorithm>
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

double InitialCleatTorque(const Scenario& scenario, const CouplingPlan& plan, model::Side side,
                          const KneeInitial& knee) {
  if (!plan.crank_coupled()) return 0.0;
  const model::PedalReference pedal =
      model::EvaluatePedalReference(scenario.crank, side, scenario.initial.crank_theta_rad);
  return model::CleatTorque(scenario.crank, pedal.q_ref_rad,
                            pedal.dq_ref_dtheta * scenario.initial.crank_omega_rad_s, knee.q_rad,
                            knee.qdot_rad_s);
}

std::int64_t IntervalOf(const Scenario& scenario, const WindowSpan& span, double t_s) {
  const double offset = (t_s - scenario.TimeAt(span.first_step)) / scenario.cosim.step_s;
  const auto j = span.first_step + static_cast<std::int64_t>(std::floor(offset));
  return std::clamp(j, span.first_step, span.last_step - 1);
}

namespace {

bool Reads(const CouplingPlan& plan, Role reader, Role producer) {
  const auto& inputs = plan.InputRoles(reader);
  return std::find(inputs.begin(), inputs.end(), producer) != inputs.end();
}

/// Jacobi reads samples k (and k-1 extrapolating); waveform the window start (its guess).
std::vector<SampleKey> StartInputs(const Scenario& scenario, Role producer,
                                   const WindowSpan& span) {
  std::vector<SampleKey> keys = {{producer, span.first_step}};
  if (scenario.cosim.scheme == CosimScheme::kJacobi && scenario.cosim.extrapolation_order == 1 &&
      span.first_step > 0) {
    keys.emplace_back(producer, span.first_step - 1);
  }
  return keys;
}

}  // namespace

PedalCoupling::PedalCoupling(const Scenario& scenario, const CouplingPlan& plan, model::Side side)
    : scenario_(scenario),
      side_(static_cast<std::size_t>(side)),
      read_(
          Reads(plan, side == model::Side::kLeft ? Role::kLeftLeg : Role::kRightLeg, Role::kCrank)),
      jacobi_(scenario.cosim.scheme == CosimScheme::kJacobi) {}

std::vector<SampleKey> PedalCoupling::ConvergedInputs(const WindowSpan& span) const {
  if (!read_) return {};
  return StartInputs(scenario_, Role::kCrank, span);
}

void PedalCoupling::Bind(const WindowInputs& inputs) {
  if (!read_) return;
  span_ = inputs.span();
  const std::int64_t step = span_.first_step;
  if (jacobi_) {
    const CrankState& now = inputs.Crank(step);
    order_ = step > 0 ? scenario_.cosim.extrapolation_order : 0;
    const CrankState& previous = order_ == 1 ? inputs.Crank(step - 1) : now;
    q_ref_now_ = now.q_ref_rad[side_];
    q_ref_rate_now_ = now.q_ref_rate_rad_s[side_];
    q_ref_previous_ = previous.q_ref_rad[side_];
    q_ref_rate_previous_ = previous.q_ref_rate_rad_s[side_];
    step_start_s_ = scenario_.TimeAt(step);
    return;
  }
  crank_.clear();
  for (std::int64_t j = span_.first_step; j <= span_.last_step; ++j) {
    const CrankState& c = inputs.Crank(j);
    crank_.push_back({c.theta_rad, c.omega_rad_s, c.alpha_rad_s2});
  }
}

double PedalCoupling::CleatTorque(double t, double q, double qdot) const {
  if (!read_) return 0.0;
  const double h = scenario_.cosim.step_s;
  if (jacobi_) {
    const double q_ref = CouplingSignal(order_, q_ref_now_, q_ref_previous_, t, step_start_s_, h);
    const double q_ref_rate =
        CouplingSignal(order_, q_ref_rate_now_, q_ref_rate_previous_, t, step_start_s_, h);
    return model::CleatTorque(scenario_.crank, q_ref, q_ref_rate, q, qdot);
  }
  const std::int64_t j = IntervalOf(scenario_, span_, t);
  const auto& a = crank_[static_cast<std::size_t>(j - span_.first_step)];
  const auto& b = crank_[static_cast<std::size_t>(j - span_.first_step + 1)];
  const double t0 = scenario_.TimeAt(j);
  const double theta = CubicHermite(t0, h, a[0], a[1], b[0], b[1], t).value;
  const double omega = CubicHermite(t0, h, a[1], a[2], b[1], b[2], t).value;
  const model::PedalReference pedal =
      model::EvaluatePedalReference(scenario_.crank, static_cast<model::Side>(side_), theta);
  return model::CleatTorque(scenario_.crank, pedal.q_ref_rad, pedal.dq_ref_dtheta * omega, q, qdot);
}

KneeCoupling::KneeCoupling(const Scenario& scenario, const CouplingPlan& plan)
    : scenario_(scenario),
      read_(Reads(plan, Role::kCrank, Role::kLeftLeg)),
      jacobi_(scenario.cosim.scheme == CosimScheme::kJacobi) {}

std::vector<SampleKey> KneeCoupling::ConvergedInputs(const WindowSpan& span) const {
  if (!read_) return {};
  std::vector<SampleKey> keys = StartInputs(scenario_, Role::kLeftLeg, span);
  for (const SampleKey& key : StartInputs(scenario_, Role::kRightLeg, span)) keys.push_back(key);
  return keys;
}

void KneeCoupling::Bind(const WindowInputs& inputs) {
  if (!read_) return;
  span_ = inputs.span();
  const std::int64_t step = span_.first_step;
  if (jacobi_) {
    order_ = step > 0 ? scenario_.cosim.extrapolation_order : 0;
    for (const Role role : {Role::kLeftLeg, Role::kRightLeg}) {
      const auto i = static_cast<std::size_t>(role);  // kLeftLeg = Side::kLeft, kRightLeg = kRight
      const LegState& now = inputs.Leg(role, step);
      const LegState& previous = order_ == 1 ? inputs.Leg(role, step - 1) : now;
      knee_q_[i] = {now.q_rad, previous.q_rad};
      knee_qdot_[i] = {now.qdot_rad_s, previous.qdot_rad_s};
    }
    step_start_s_ = scenario_.TimeAt(step);
    return;
  }
  for (const Role role : {Role::kLeftLeg, Role::kRightLeg}) {
    auto& points = knees_[static_cast<std::size_t>(role)];
    points.clear();
    for (std::int64_t j = span_.first_step; j <= span_.last_step; ++j) {
      const LegState& leg = inputs.Leg(role, j);
      points.push_back({leg.q_rad, leg.qdot_rad_s, leg.qddot_rad_s2});
    }
  }
}

std::pair<double, double> KneeCoupling::Knee(std::size_t i, double t) const {
  const double h = scenario_.cosim.step_s;
  if (jacobi_) {
    return {CouplingSignal(order_, knee_q_[i][0], knee_q_[i][1], t, step_start_s_, h),
            CouplingSignal(order_, knee_qdot_[i][0], knee_qdot_[i][1], t, step_start_s_, h)};
  }
  const std::int64_t j = IntervalOf(scenario_, span_, t);
  const auto& a = knees_[i][static_cast<std::size_t>(j - span_.first_step)];
  const auto& b = knees_[i][static_cast<std::size_t>(j - span_.first_step + 1)];
  const double t0 = scenario_.TimeAt(j);
  return {CubicHermite(t0, h, a[0], a[1], b[0], b[1], t).value,
          CubicHermite(t0, h, a[1], a[2], b[1], b[2], t).value};
}

}  // namespace kneecosim
