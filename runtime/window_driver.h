#pragma once
/// @file
/// The window driver: the loop every participant runs, whatever the transport, written once.
/// It integrates iteration i of window n as soon as the inputs of that iteration are in its
/// store and the orchestrator's grant covers the window, publishes the waveform with its
/// residual, and takes the same convergence decision as every other participant from the
/// residuals it receives (no extra message round). Nothing in it waits: the transport calls
/// Advance whenever something arrived.
///
/// The recorder is the orchestrator's side: it assembles the trajectory rows from the converged
/// waveforms only, in step order, and counts iterations per window.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "runtime/participant.h"
#include "runtime/trajectory.h"
#include "runtime/waveform.h"

namespace kneecosim {

/// Drives one participant through the windows of a run.
class ParticipantDriver {
 public:
  /// `store` receives every waveform the transport delivers (and this participant's own).
  ParticipantDriver(Participant& participant, const Scenario& scenario, const CouplingPlan& plan,
                    WaveformStore& store);

  /// Integrates every iteration the store and the grant allow (steps up to and including
  /// `granted_until_step` may be taken; -1 allows the initial waveform only). Returns the
  /// waveforms to publish, in order; they are already in the participant's own store. Throws
  /// ConvergenceError when a window fails, SolverError / NumericalError naming the window.
  std::vector<Waveform> Advance(std::int64_t granted_until_step);

  bool done() const { return window_ >= window_count_; }
  /// Goes on from the start of `window` (iteration 1), whatever it was doing: the store has
  /// been Reset to the restart point there.
  void RestartAt(std::int64_t window);
  /// The window being worked on (-1: initialisation) and its iteration.
  std::int64_t window() const { return window_; }
  int iteration() const { return iteration_; }
  /// What the participant waits for, for timeout messages ("the crank's waveform of window 3
  /// iteration 2", "the orchestrator's grant of step 499").
  std::string Waiting(std::int64_t granted_until_step) const;

 private:
  /// The first input of iteration `iteration_` of `span` not in the store, or "".
  std::string MissingInput(const WindowSpan& span) const;
  Waveform Iterate(const WindowSpan& span);
  void NextWindow();

  Participant& participant_;
  const Scenario& scenario_;
  const CouplingPlan& plan_;
  WaveformStore& store_;
  const Role role_;
  const std::int64_t window_count_;
  std::int64_t window_ = -1;
  int iteration_ = 1;
};

/// Iterations per window and exchanges, for run.json and the screen (docs/waveform.md).
struct SchemeStats {
  std::string scheme;  ///< "waveform" or "jacobi"
  std::int64_t window_steps = 1;
  std::int64_t windows = 0;                       ///< windows converged
  std::int64_t iterations = 0;                    ///< summed over windows: the exchange rounds
  int max_iterations = 0;                         ///< most iterations a window took
  std::vector<std::int64_t> iteration_histogram;  ///< [i]: windows that took i iterations
  double max_residual_accepted = 0.0;
  std::int64_t waveforms = 0;  ///< waveform samples recorded (all roles and iterations)
  double MeanIterations() const { return windows > 0 ? double(iterations) / windows : 0.0; }
  /// Exchange rounds per macro step: iterations / steps.
  double ExchangesPerStep(std::int64_t steps) const {
    return steps > 0 ? double(iterations) / double(steps) : 0.0;
  }
};

/// A restart point as the recorder passed it: rows 0 .. point.step are out, and `stats` counts
/// windows 0 .. point.window - 1.
struct RecorderCheckpoint {
  RestartPoint point;
  SchemeStats stats;
};
/// A restart point passed: its step (its row went to the row sink just before), and `take`,
/// which makes the RecorderCheckpoint (its samples are copied only if someone asks: a restart
/// point passes every window). `final`: the stepping is about to fail; this is the newest point
/// passed, its last chance to be kept. `take` is valid during the call only.
using CheckpointCallback = std::function<void(
    std::int64_t step, const std::function<RecorderCheckpoint()>& take, bool final)>;

/// The orchestrator's recorder: every row of trajectory.csv from converged samples only.
class WindowRecorder {
 public:
  /// `on_checkpoint` (if set) is called at every restart point (every
  /// scenario.CheckpointSteps() steps); with `resume` the recording goes on after its row.
  WindowRecorder(const Scenario& scenario, const CouplingPlan& plan, RowSink sink,
                 CheckpointCallback on_checkpoint = {}, const RecorderCheckpoint* resume = nullptr);
  /// Adds a waveform of any role; emits every row that is now complete. Throws
  /// ConvergenceError when a window failed.
  void Add(const Waveform& waveform);
  /// Next row to emit (rows 0 .. StepCount()); done when it is past StepCount().
  std::int64_t next_row() const { return next_row_; }
  bool done() const { return next_row_ > scenario_.StepCount(); }
  /// The window being iterated and the newest iteration seen of it.
  std::int64_t window() const { return store_.settled_windows(); }
  int iteration() const { return newest_iteration_; }
  /// The latest iteration received per role for the current window (0: none), and the newest
  /// step each role has published converged, for "who is missing" messages.
  std::string Missing() const;
  const SchemeStats& stats() const { return stats_; }
  /// The newest restart point passed (or resumed from); nullopt before the first.
  std::optional<RecorderCheckpoint> latest_checkpoint() const;
  /// Hands the newest restart point to the checkpoint callback as the final one (the stepping
  /// failed); never throws.
  void FinalCheckpoint() const;

 private:
  void Emit();
  void Count(std::int64_t window);

  const Scenario& scenario_;
  const CouplingPlan& plan_;
  WaveformStore store_;
  RowSink sink_;
  CheckpointCallback on_checkpoint_;
  std::int64_t next_row_ = 0;
  std::int64_t counted_windows_ = 0;  ///< windows whose last row is out
  std::int64_t seen_settled_ = 0;
  int newest_iteration_ = 0;
  std::map<std::int64_t, std::int64_t> waveforms_of_window_;  ///< not yet counted
  SchemeStats stats_;
  /// The newest restart point passed: its window (-1: none) and the counts there. Its samples
  /// stay in the store (nothing before its step - tau/h - 2 is discarded).
  std::int64_t latest_window_ = -1;
  SchemeStats latest_stats_;
};

}  // namespace kneecosim
