#include "runtime/waveform.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "model/errors.h"

namespace kneecosim {

WindowSpan WindowAt(const Scenario& scenario, std::int64_t index) {
  const std::int64_t w = scenario.WindowSteps();
  return {index, index * w, std::min((index + 1) * w, scenario.StepCount())};
}

CouplingPlan::CouplingPlan(const Scenario& scenario) {
  const bool waveform = scenario.cosim.scheme == CosimScheme::kWaveform;
  crank_coupled_ = scenario.crank.cleat_stiffness != 0.0 || scenario.crank.cleat_damping != 0.0;
  delay_iterated_ = waveform && scenario.WindowSteps() > scenario.DelaySteps() &&
                    scenario.right_drive_gain != 0.0;
  auto& left = inputs_[Index(Role::kLeftLeg)];
  auto& right = inputs_[Index(Role::kRightLeg)];
  auto& crank = inputs_[Index(Role::kCrank)];
  right.push_back(Role::kLeftLeg);  // the tau link
  // Jacobi reads the crank link whatever its gain: its bytes do not change (docs/waveform.md).
  if (crank_coupled_ || !waveform) {
    left.push_back(Role::kCrank);
    right.push_back(Role::kCrank);
    crank = {Role::kLeftLeg, Role::kRightLeg};
  }
  if (!waveform) return;
  if (crank_coupled_) {
    iterated_[Index(Role::kLeftLeg)] = {Role::kCrank};
    iterated_[Index(Role::kRightLeg)] = {Role::kCrank};
    iterated_[Index(Role::kCrank)] = {Role::kLeftLeg, Role::kRightLeg};
  }
  if (delay_iterated_) {
    auto& it = iterated_[Index(Role::kRightLeg)];
    it.insert(it.begin(), Role::kLeftLeg);
  }
  for (const Role reader : kAllRoles) {
    for (const Role producer : iterated_[Index(reader)]) counts_[Index(producer)] = true;
  }
}

std::vector<Role> CouplingPlan::HeardRoles(Role role) const {
  std::vector<Role> heard = InputRoles(role);
  if (!heard.empty()) {
    for (const Role other : kAllRoles) {
      if (other != role && ResidualCounts(other) &&
          std::find(heard.begin(), heard.end(), other) == heard.end()) {
        heard.push_back(other);
      }
    }
  }
  std::sort(heard.begin(), heard.end());
  return heard;
}

double LargerResidual(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::numeric_limits<double>::quiet_NaN();
  return std::max(a, b);
}

double CouplingPlan::Residual(const Sample& now, const Sample& before) const {
  double worst = 0.0;
  const auto take = [&worst](double a, double b) {
    worst = LargerResidual(worst, std::fabs(a - b));
  };
  if (const auto* leg = std::get_if<LegState>(&now)) {
    const auto& old = std::get<LegState>(before);
    if (crank_coupled_) {
      take(leg->q_rad, old.q_rad);
      take(leg->qdot_rad_s, old.qdot_rad_s);
      take(leg->qddot_rad_s2, old.qddot_rad_s2);
    }
    if (delay_iterated_ && leg->role == Role::kLeftLeg) {
      take(leg->kink_torque, old.kink_torque);
      take(leg->kink_torque_rate, old.kink_torque_rate);
    }
  } else if (crank_coupled_) {
    const auto& crank = std::get<CrankState>(now);
    const auto& old = std::get<CrankState>(before);
    take(crank.theta_rad, old.theta_rad);
    take(crank.omega_rad_s, old.omega_rad_s);
    take(crank.alpha_rad_s2, old.alpha_rad_s2);
  }
  return worst;
}

std::vector<Sample> GuessWaveform(const Sample& start, const WindowSpan& span,
                                  const Scenario& scenario) {
  std::vector<Sample> points;
  points.reserve(static_cast<std::size_t>(span.last_step - span.first_step));
  const double t0 = scenario.TimeAt(span.first_step);
  for (std::int64_t step = span.first_step + 1; step <= span.last_step; ++step) {
    const double dt = scenario.TimeAt(step) - t0;
    if (const auto* leg = std::get_if<LegState>(&start)) {
      LegState guess = *leg;
      guess.step = step;
      guess.q_rad = leg->q_rad + leg->qdot_rad_s * dt + 0.5 * leg->qddot_rad_s2 * dt * dt;
      guess.qdot_rad_s = leg->qdot_rad_s + leg->qddot_rad_s2 * dt;
      guess.kink_torque = leg->kink_torque + leg->kink_torque_rate * dt;
      points.emplace_back(guess);
    } else {
      const auto& crank = std::get<CrankState>(start);
      CrankState guess = crank;
      guess.step = step;
      guess.theta_rad =
          crank.theta_rad + crank.omega_rad_s * dt + 0.5 * crank.alpha_rad_s2 * dt * dt;
      guess.omega_rad_s = crank.omega_rad_s + crank.alpha_rad_s2 * dt;
      points.emplace_back(guess);
    }
  }
  return points;
}

// ---- WaveformStore

WaveformStore::WaveformStore(const Scenario& scenario, const CouplingPlan& plan)
    : scenario_(scenario), plan_(plan) {}

bool WaveformStore::Insert(const Waveform& waveform) {
  const WaveformKey key{waveform.role, waveform.window, waveform.iteration};
  if (waveforms_.contains(key)) return false;
  const bool converged_on_arrival = waveform.window < 0 || !plan_.Iterates(waveform.role);
  if (waveform.window < discarded_windows_) {
    // A late copy (a transport repairs a lost sample while the consumer worked on): its points
    // may still be needed (the tau link reads 100 steps back), the waveform itself is not.
    if (converged_on_arrival && waveform.iteration <= 1) {
      Converge(waveform);
      return true;
    }
    const auto it = decided_.find(waveform.window);
    if (it != decided_.end() && it->second.first == waveform.iteration) {
      Converge(waveform);
      return true;
    }
    return false;
  }
  const Waveform& stored = waveforms_.emplace(key, waveform).first->second;
  newest_window_ = std::max(newest_window_, waveform.window);
  if (converged_on_arrival) {
    if (waveform.iteration <= 1) Converge(stored);
  } else if (waveform.window < settled_windows_) {
    // Decided before this role's waveform came (its residual did not count).
    const auto it = decided_.find(waveform.window);
    if (it != decided_.end() && it->second.first == waveform.iteration) Converge(stored);
  }
  Settle();
  return true;
}

const Waveform* WaveformStore::Find(Role role, std::int64_t window, int iteration) const {
  const auto it = waveforms_.find({role, window, iteration});
  return it == waveforms_.end() ? nullptr : &it->second;
}

const Waveform* WaveformStore::Previous(Role role, std::int64_t window, int iteration) const {
  if (iteration <= 1) return nullptr;
  return Find(role, window, plan_.Iterates(role) ? iteration - 1 : 1);
}

WindowDecision WaveformStore::Decide(std::int64_t window) const {
  std::vector<Role> counted;
  for (const Role role : kAllRoles) {
    if (plan_.ResidualCounts(role)) counted.push_back(role);
  }
  if (counted.empty()) return {WindowDecision::State::kConverged, 1};
  const int max_iterations = scenario_.MaxIterations();
  std::vector<double> residuals;
  for (int iteration = 1; iteration <= max_iterations; ++iteration) {
    bool accepted = true;
    double largest = 0.0;
    for (const Role role : counted) {
      if (!plan_.Iterates(role) && iteration > 1) continue;  // its iteration 1 is final: 0
      const Waveform* waveform = Find(role, window, iteration);
      if (waveform == nullptr) return {WindowDecision::State::kPending, iteration};
      if (!(waveform->residual <= scenario_.cosim.tolerance)) accepted = false;
      largest = LargerResidual(largest, waveform->residual);
    }
    if (accepted) return {WindowDecision::State::kConverged, iteration};
    residuals.push_back(largest);
    if (WindowStalled(residuals)) return {WindowDecision::State::kFailed, iteration, true};
  }
  return {WindowDecision::State::kFailed, max_iterations};
}

bool WindowStalled(std::span<const double> residuals) {
  const std::size_t n = residuals.size();
  if (n < 3) return false;
  const double last = residuals[n - 1], before = residuals[n - 2], first = residuals[n - 3];
  const double largest = *std::max_element(residuals.begin(), residuals.end());
  // NaN compares false: a NaN residual is never a stall (the window fails at max_iterations).
  return before > first / 2 && last > before / 2 && last <= kStallFraction * largest;
}

std::vector<double> WaveformStore::ResidualHistory(std::int64_t window, int iterations) const {
  std::vector<double> history;
  for (int iteration = 1; iteration <= iterations; ++iteration) {
    double largest = 0.0;
    for (const Role role : kAllRoles) {
      if (!plan_.ResidualCounts(role) || (!plan_.Iterates(role) && iteration > 1)) continue;
      if (const Waveform* waveform = Find(role, window, iteration)) {
        largest = LargerResidual(largest, waveform->residual);
      }
    }
    history.push_back(largest);
  }
  return history;
}

std::string DescribeWindow(const Scenario& scenario, const WindowSpan& span) {
  return fmt::format("window {} (t = {} to {} s, steps {} to {})", span.index,
                     scenario.TimeAt(span.first_step), scenario.TimeAt(span.last_step),
                     span.first_step, span.last_step);
}

void WaveformStore::ThrowIfFailed(std::int64_t window) const {
  const WindowDecision decision = Decide(window);
  if (decision.state != WindowDecision::State::kFailed) return;
  std::vector<std::string> residuals;
  for (const Role role : kAllRoles) {
    const int iteration = plan_.Iterates(role) ? decision.iteration : 1;
    const Waveform* waveform = Find(role, window, iteration);
    if (!plan_.ResidualCounts(role)) {
      residuals.push_back(fmt::format("{} - (nobody iterates on it)", RoleName(role)));
    } else if (waveform == nullptr) {
      residuals.push_back(fmt::format("{} ?", RoleName(role)));
    } else {
      residuals.push_back(
          fmt::format("{} {:.3g}", RoleName(role),
                      !plan_.Iterates(role) && decision.iteration > 1 ? 0.0 : waveform->residual));
    }
  }
  const std::vector<double> history = ResidualHistory(window, decision.iteration);
  std::vector<std::string> history_text;
  for (const double residual : history) history_text.push_back(fmt::format("{:.2g}", residual));
  if (decision.stalled) {
    // The noise it stalls at, with a margin: a tolerance above it converges.
    const double noise = *std::max_element(history.end() - 3, history.end());
    throw ConvergenceError(fmt::format(
        "{} stopped converging at iteration {}: the largest residual did not halve in two "
        "iterations (by iteration: {}); residuals at iteration {}: {}; cosim.tolerance = {} is "
        "below the noise of the window's outputs, and more iterations (cosim.max_iterations) "
        "will not help: raise cosim.tolerance to {:.1g} or more",
        DescribeWindow(scenario_, WindowAt(scenario_, window)), decision.iteration,
        fmt::join(history_text, ", "), decision.iteration, fmt::join(residuals, ", "),
        scenario_.cosim.tolerance, 2 * noise));
  }
  throw ConvergenceError(fmt::format(
      "{} did not converge in {} iterations (cosim.max_iterations): residuals at iteration {}: "
      "{} (largest by iteration: {}); cosim.tolerance = {}; raise cosim.max_iterations or "
      "cosim.tolerance, or shorten cosim.window",
      DescribeWindow(scenario_, WindowAt(scenario_, window)), decision.iteration,
      decision.iteration, fmt::join(residuals, ", "), fmt::join(history_text, ", "),
      scenario_.cosim.tolerance));
}

void WaveformStore::Converge(const Waveform& waveform) {
  for (const Sample& point : waveform.points) {
    if (StepOf(point) < discarded_steps_) continue;
    RoleSamples& samples = converged_[static_cast<std::size_t>(RoleOf(point))];
    const std::int64_t step = StepOf(point);
    if (samples.items.empty()) samples.base = step;
    while (step < samples.base) {  // rare: a late sample from before the first one kept
      samples.items.emplace_front();
      --samples.base;
    }
    const auto index = static_cast<std::size_t>(step - samples.base);
    if (index >= samples.items.size()) samples.items.resize(index + 1);
    if (!samples.items[index]) samples.items[index] = point;
  }
}

void WaveformStore::Settle() {
  // Not past the newest window heard of: a window nobody iterates on is decided before any of
  // its waveforms came, and settling all of them at once would keep a decision per window of
  // the run.
  while (settled_windows_ < scenario_.WindowCount() && settled_windows_ <= newest_window_) {
    const WindowDecision decision = Decide(settled_windows_);
    if (decision.state != WindowDecision::State::kConverged) return;
    double accepted = 0.0;
    for (const Role role : kAllRoles) {
      const bool counted =
          plan_.ResidualCounts(role) && (plan_.Iterates(role) || decision.iteration == 1);
      const Waveform* waveform =
          Find(role, settled_windows_, plan_.Iterates(role) ? decision.iteration : 1);
      if (counted && waveform != nullptr) accepted = std::max(accepted, waveform->residual);
      if (waveform != nullptr && plan_.Iterates(role)) Converge(*waveform);
    }
    decided_[settled_windows_] = {decision.iteration, accepted};
    ++settled_windows_;
  }
}

const Sample* WaveformStore::Converged(Role role, std::int64_t step) const {
  const RoleSamples& samples = converged_[static_cast<std::size_t>(role)];
  if (samples.items.empty() || step < samples.base) return nullptr;
  const auto index = static_cast<std::size_t>(step - samples.base);
  if (index >= samples.items.size() || !samples.items[index]) return nullptr;
  return &*samples.items[index];
}

int WaveformStore::ConvergedIteration(std::int64_t window) const {
  const auto it = decided_.find(window);
  return it == decided_.end() ? 0 : it->second.first;
}

double WaveformStore::AcceptedResidual(std::int64_t window) const {
  const auto it = decided_.find(window);
  return it == decided_.end() ? 0.0 : it->second.second;
}

void WaveformStore::DiscardBefore(std::int64_t step, std::int64_t window) {
  for (RoleSamples& samples : converged_) {
    while (!samples.items.empty() && samples.base < step) {
      samples.items.pop_front();
      ++samples.base;
    }
  }
  for (auto it = waveforms_.begin(); it != waveforms_.end();) {
    it = std::get<1>(it->first) < window ? waveforms_.erase(it) : std::next(it);
  }
  // Decisions are kept longer: a late final waveform of a role whose residual did not count
  // still needs its window's decision.
  decided_.erase(decided_.begin(), decided_.lower_bound(window - kDecisionsKept));
  discarded_windows_ = std::max(discarded_windows_, window);
  discarded_steps_ = std::max(discarded_steps_, step);
}

void WaveformStore::Reset(const RestartPoint& point) {
  waveforms_.clear();
  decided_.clear();
  for (RoleSamples& samples : converged_) samples = RoleSamples{};
  settled_windows_ = std::max<std::int64_t>(point.window, 0);
  newest_window_ = point.window - 1;
  discarded_windows_ = point.window < 0 ? -1 : point.window;
  discarded_steps_ = std::numeric_limits<std::int64_t>::min();
  if (point.window < 0) return;  // from the very start: nothing converged yet
  Converge(Waveform{Role::kLeftLeg, point.window - 1, 0, 0.0, point.samples});
  discarded_steps_ = point.step - scenario_.DelaySteps() - 2;
}

RestartPoint WaveformStore::Collect(std::int64_t window) const {
  const WindowSpan span = WindowAt(scenario_, window);
  RestartPoint point{window, span.first_step, {}};
  point.samples.reserve(3 * static_cast<std::size_t>(scenario_.DelaySteps() + 3));
  for (const Role role : kAllRoles) {
    if (Converged(role, span.first_step) == nullptr) {
      throw ProtocolError(
          fmt::format("no restart point at {}: the {}'s converged sample of step {} "
                      "is not held",
                      DescribeWindow(scenario_, span), RoleName(role), span.first_step));
    }
    for (std::int64_t step = span.first_step - scenario_.DelaySteps() - 2; step <= span.first_step;
         ++step) {
      if (const Sample* sample = Converged(role, step)) point.samples.push_back(*sample);
    }
  }
  return point;
}

// ---- WindowInputs

WindowInputs::WindowInputs(const WaveformStore& store, const Scenario& scenario,
                           const CouplingPlan& plan, Role reader, const WindowSpan& span,
                           int iteration)
    : store_(store), scenario_(scenario), span_(span), iteration_(iteration) {
  for (const Role producer : plan.IteratedInputRoles(reader)) {
    const auto index = static_cast<std::size_t>(producer);
    std::vector<const Sample*>& points = window_points_[index];
    if (iteration <= 1) {
      const Sample* start = store.Converged(producer, span.first_step);
      if (start == nullptr) {
        throw ProtocolError(fmt::format("{} cannot guess its input over {}: missing {} step {}",
                                        RoleName(reader), DescribeWindow(scenario, span),
                                        RoleName(producer), span.first_step));
      }
      guesses_[index] = GuessWaveform(*start, span, scenario);
      for (const Sample& point : guesses_[index]) points.push_back(&point);
    } else {
      const Waveform* previous = store.Previous(producer, span.index, iteration);
      if (previous == nullptr) {
        throw ProtocolError(
            fmt::format("{} cannot take iteration {} of {}: missing the {}'s "
                        "waveform of iteration {}",
                        RoleName(reader), iteration, DescribeWindow(scenario, span),
                        RoleName(producer), iteration - 1));
      }
      for (const Sample& point : previous->points) points.push_back(&point);
    }
  }
}

const Sample& WindowInputs::Point(Role role, std::int64_t step) const {
  const auto& points = window_points_[static_cast<std::size_t>(role)];
  if (step > span_.first_step && !points.empty()) {
    return *points[static_cast<std::size_t>(step - span_.first_step - 1)];
  }
  const Sample* sample = store_.Converged(role, step);
  if (sample == nullptr) {
    throw ProtocolError(fmt::format("missing input: {} step {} (converged) for {}", RoleName(role),
                                    step, DescribeWindow(scenario_, span_)));
  }
  return *sample;
}

const LegState& WindowInputs::Leg(Role role, std::int64_t step) const {
  const auto* leg = std::get_if<LegState>(&Point(role, step));
  if (leg == nullptr)
    throw ProtocolError(fmt::format("input {} step {} is not a leg", RoleName(role), step));
  return *leg;
}

const CrankState& WindowInputs::Crank(std::int64_t step) const {
  const auto* crank = std::get_if<CrankState>(&Point(Role::kCrank, step));
  if (crank == nullptr)
    throw ProtocolError(fmt::format("input crank step {} is not a crank", step));
  return *crank;
}

}  // namespace kneecosim
