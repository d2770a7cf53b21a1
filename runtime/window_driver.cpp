#include "runtime/window_driver.h"

#include <fmt/format.h>

#include <algorithm>

#include "model/errors.h"

namespace kneecosim {

ParticipantDriver::ParticipantDriver(Participant& participant, const Scenario& scenario,
                                     const CouplingPlan& plan, WaveformStore& store)
    : participant_(participant),
      scenario_(scenario),
      plan_(plan),
      store_(store),
      role_(participant.role()),
      window_count_(scenario.WindowCount()) {}

std::string ParticipantDriver::MissingInput(const WindowSpan& span) const {
  if (iteration_ == 1) {
    std::vector<SampleKey> keys = participant_.ConvergedInputs(span);
    for (const Role producer : plan_.IteratedInputRoles(role_)) {
      keys.emplace_back(producer, span.first_step);  // its guess starts there
    }
    for (const auto& [role, step] : keys) {
      if (store_.Converged(role, step) == nullptr) {
        return fmt::format("the {}'s converged sample of step {}", RoleName(role), step);
      }
    }
    return "";
  }
  const WindowDecision decision = store_.Decide(span.index);
  if (decision.state == WindowDecision::State::kPending && decision.iteration < iteration_) {
    std::vector<std::string> missing;
    for (const Role role : kAllRoles) {
      const bool counted =
          plan_.ResidualCounts(role) && (plan_.Iterates(role) || decision.iteration == 1);
      if (counted && store_.Find(role, span.index, decision.iteration) == nullptr) {
        missing.push_back(RoleName(role));
      }
    }
    return fmt::format("the residual of iteration {} of window {} from {}", decision.iteration,
                       span.index, fmt::join(missing, ", "));
  }
  for (const Role producer : plan_.IteratedInputRoles(role_)) {
    if (store_.Previous(producer, span.index, iteration_) == nullptr) {
      return fmt::format("the {}'s waveform of window {} iteration {}", RoleName(producer),
                         span.index, plan_.Iterates(producer) ? iteration_ - 1 : 1);
    }
  }
  return "";
}

Waveform ParticipantDriver::Iterate(const WindowSpan& span) {
  const WindowInputs inputs(store_, scenario_, plan_, role_, span, iteration_);
  Waveform waveform{role_, span.index, iteration_, 0.0, {}};
  try {
    waveform.points = participant_.Integrate(inputs);
  } catch (const SolverError& error) {
    throw SolverError(fmt::format("{} (iteration {} of {})", error.what(), iteration_,
                                  DescribeWindow(scenario_, span)));
  } catch (const NumericalError& error) {
    throw NumericalError(fmt::format("{} (iteration {} of {})", error.what(), iteration_,
                                     DescribeWindow(scenario_, span)));
  }
  if (plan_.ResidualCounts(role_)) {
    // Against this participant's own previous iteration (the guess for iteration 1).
    std::vector<Sample> guess;
    const std::vector<Sample>* before = nullptr;
    if (iteration_ == 1) {
      guess = GuessWaveform(*store_.Converged(role_, span.first_step), span, scenario_);
      before = &guess;
    } else {
      before = &store_.Find(role_, span.index, iteration_ - 1)->points;
    }
    for (std::size_t i = 0; i < waveform.points.size(); ++i) {
      waveform.residual =
          LargerResidual(waveform.residual, plan_.Residual(waveform.points[i], (*before)[i]));
    }
  }
  store_.Insert(waveform);
  return waveform;
}

void ParticipantDriver::NextWindow() {
  ++window_;
  iteration_ = 1;
  if (window_ < window_count_) {
    const WindowSpan span = WindowAt(scenario_, window_);
    // Keep what the tau link and Jacobi's extrapolation still read, and the previous window.
    store_.DiscardBefore(span.first_step - scenario_.DelaySteps() - 2, window_ - 1);
  }
}

void ParticipantDriver::RestartAt(std::int64_t window) {
  window_ = window;
  iteration_ = 1;
}

std::vector<Waveform> ParticipantDriver::Advance(std::int64_t granted_until_step) {
  std::vector<Waveform> published;
  while (!done()) {
    if (window_ < 0) {
      if (granted_until_step < -1) break;
      for (const auto& [role, step] : participant_.InitialInputs()) {
        if (store_.Converged(role, step) == nullptr) return published;
      }
      Waveform initial{role_, -1, 0, 0.0, participant_.Initialize(store_)};
      store_.Insert(initial);
      published.push_back(std::move(initial));
      NextWindow();
      continue;
    }
    const WindowSpan span = WindowAt(scenario_, window_);
    if (granted_until_step < span.last_step - 1) break;
    if (iteration_ > 1) {
      // Iteration iteration_ - 1 is published: is the window decided?
      const WindowDecision decision = store_.Decide(window_);
      // Converged at an iteration this participant has published: on to the next window. (A
      // decision can also name the iteration about to be taken, when the residuals that count
      // are known before it: this participant's outputs of it are then the final ones.)
      if (decision.state == WindowDecision::State::kConverged && decision.iteration < iteration_) {
        NextWindow();
        continue;
      }
      if (decision.state == WindowDecision::State::kFailed) store_.ThrowIfFailed(window_);
    }
    if (!MissingInput(span).empty()) break;
    published.push_back(Iterate(span));
    if (!plan_.Iterates(role_)) {
      NextWindow();  // it reads nothing of this window: iteration 1 is final
    } else {
      ++iteration_;
    }
  }
  return published;
}

std::string ParticipantDriver::Waiting(std::int64_t granted_until_step) const {
  if (done()) return "nothing (done)";
  if (window_ < 0) {
    if (granted_until_step < -1) return "the orchestrator's first grant";
    for (const auto& [role, step] : participant_.InitialInputs()) {
      if (store_.Converged(role, step) == nullptr) {
        return fmt::format("the {}'s initial sample of step {}", RoleName(role), step);
      }
    }
    return "nothing";
  }
  const WindowSpan span = WindowAt(scenario_, window_);
  if (granted_until_step < span.last_step - 1) {
    return fmt::format("the orchestrator's grant of step {} (granted until step {})",
                       span.last_step - 1, granted_until_step);
  }
  const std::string missing = MissingInput(span);
  return fmt::format("{} for iteration {} of {}", missing.empty() ? "nothing" : missing, iteration_,
                     DescribeWindow(scenario_, span));
}

// ---- WindowRecorder

WindowRecorder::WindowRecorder(const Scenario& scenario, const CouplingPlan& plan, RowSink sink,
                               CheckpointCallback on_checkpoint, const RecorderCheckpoint* resume)
    : scenario_(scenario),
      plan_(plan),
      store_(scenario, plan),
      sink_(std::move(sink)),
      on_checkpoint_(std::move(on_checkpoint)) {
  stats_.scheme = CosimSchemeName(scenario.cosim.scheme);
  stats_.window_steps = scenario.WindowSteps();
  if (resume != nullptr) {
    store_.Reset(resume->point);
    next_row_ = resume->point.step + 1;
    counted_windows_ = resume->point.window;
    seen_settled_ = resume->point.window;
    stats_ = resume->stats;
    latest_window_ = resume->point.window;
    latest_stats_ = resume->stats;
  }
}

std::optional<RecorderCheckpoint> WindowRecorder::latest_checkpoint() const {
  if (latest_window_ < 0) return std::nullopt;
  return RecorderCheckpoint{store_.Collect(latest_window_), latest_stats_};
}

void WindowRecorder::FinalCheckpoint() const {
  if (!on_checkpoint_ || latest_window_ < 0) return;
  try {
    on_checkpoint_(
        WindowAt(scenario_, latest_window_).first_step, [this] { return *latest_checkpoint(); },
        true);
  } catch (const std::exception&) {
    // The run is failing anyway; its own error is the one to report.
  }
}

void WindowRecorder::Add(const Waveform& waveform) {
  if (!store_.Insert(waveform)) return;
  // Counted with its window (the initial waveform with window 0), so that the counts at a
  // restart point are those of the windows before it, whatever arrived early.
  const std::int64_t counted_with = std::max<std::int64_t>(waveform.window, 0);
  if (counted_with < counted_windows_) {
    ++stats_.waveforms;  // a late copy of a counted window's waveform
  } else {
    ++waveforms_of_window_[counted_with];
  }
  if (waveform.window == store_.settled_windows()) {
    newest_iteration_ = std::max(newest_iteration_, waveform.iteration);
  }
  if (seen_settled_ < store_.settled_windows()) {
    seen_settled_ = store_.settled_windows();
    newest_iteration_ = 0;
  }
  if (store_.settled_windows() < scenario_.WindowCount()) {
    store_.ThrowIfFailed(store_.settled_windows());
  }
  Emit();
}

void WindowRecorder::Count(std::int64_t window) {
  const int iterations = store_.ConvergedIteration(window);
  ++stats_.windows;
  stats_.iterations += iterations;
  stats_.max_iterations = std::max(stats_.max_iterations, iterations);
  if (stats_.iteration_histogram.size() <= static_cast<std::size_t>(iterations)) {
    stats_.iteration_histogram.resize(static_cast<std::size_t>(iterations) + 1, 0);
  }
  ++stats_.iteration_histogram[static_cast<std::size_t>(iterations)];
  stats_.max_residual_accepted =
      std::max(stats_.max_residual_accepted, store_.AcceptedResidual(window));
  const auto it = waveforms_of_window_.find(window);
  if (it != waveforms_of_window_.end()) {
    stats_.waveforms += it->second;
    waveforms_of_window_.erase(it);
  }
}

void WindowRecorder::Emit() {
  const std::int64_t before = next_row_;
  const std::int64_t window_steps = scenario_.WindowSteps();
  const std::int64_t checkpoint_steps = scenario_.CheckpointSteps();
  while (next_row_ <= scenario_.StepCount()) {
    const Sample* left = store_.Converged(Role::kLeftLeg, next_row_);
    const Sample* right = store_.Converged(Role::kRightLeg, next_row_);
    const Sample* crank = store_.Converged(Role::kCrank, next_row_);
    if (left == nullptr || right == nullptr || crank == nullptr) break;
    const auto& l = std::get<LegState>(*left);
    const auto& r = std::get<LegState>(*right);
    const auto& c = std::get<CrankState>(*crank);
    const std::int64_t row = next_row_;
    sink_(row, TrajectoryRow{scenario_.TimeAt(row), l.q_rad, l.qdot_rad_s, l.drive_torque, r.q_rad,
                             r.qdot_rad_s, r.drive_torque, c.theta_rad, c.omega_rad_s});
    ++next_row_;
    // A window is counted once its last row is out (its decision is known: its samples are).
    while (counted_windows_ < scenario_.WindowCount() &&
           WindowAt(scenario_, counted_windows_).last_step <= row) {
      Count(counted_windows_++);
    }
    if (row > 0 && row < scenario_.StepCount() && row % checkpoint_steps == 0) {
      latest_window_ = row / window_steps;
      latest_stats_ = stats_;
      if (on_checkpoint_) {
        on_checkpoint_(
            row, [this] { return *latest_checkpoint(); }, false);
      }
    }
  }
  if (next_row_ != before) {
    // Keep what the newest restart point holds, and the window of the last row emitted.
    const std::int64_t kept_from =
        latest_window_ >= 0 ? WindowAt(scenario_, latest_window_).first_step : next_row_ - 1;
    store_.DiscardBefore(kept_from - scenario_.DelaySteps() - 2,
                         (next_row_ - 1) / window_steps - 1);
  }
}

std::string WindowRecorder::Missing() const {
  std::vector<std::string> missing;
  for (const Role role : kAllRoles) {
    if (store_.Converged(role, next_row_) == nullptr) missing.push_back(RoleName(role));
  }
  const std::int64_t window = store_.settled_windows();
  const WindowDecision decision = store_.Decide(window);
  return fmt::format(
      "trajectory row {} lacks the converged sample of {} ({}, iteration {} "
      "pending)",
      next_row_, fmt::join(missing, ", "), DescribeWindow(scenario_, WindowAt(scenario_, window)),
      decision.iteration);
}

}  // namespace kneecosim
