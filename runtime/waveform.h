#pragma once
/// @file
/// Windowed waveform iteration (docs/waveform.md), transport-free.
///
/// Window n covers the macro steps [n W, min((n+1) W, N)]. A participant's output over a window
/// is a Waveform: its samples at the window's macro points, each exchanged signal with its first
/// derivative, so that a consumer evaluates an input at any t by cubic Hermite interpolation over
/// [t_j, t_j+1] (O(h^4)). Iteration 0 is the guess (each input extrapolated from its producer's
/// sample at the window start at constant second derivative); iteration i >= 1 integrates the
/// window from its start with the inputs of iteration i - 1. The window is done at the first
/// iteration in which every residual that counts is <= tolerance.
///
/// Jacobi (docs/waveform.md) is the same engine with W = 1 and one iteration: its inputs are
/// only samples of earlier, converged windows (held or extrapolated), so nothing is iterated.
///
/// The structure is exploited statically (CouplingPlan): a link whose gain is zero is not read,
/// the tau link is read from converged windows when W <= tau / h, a participant that reads no
/// input of the window being iterated needs one iteration, and only the residuals of outputs
/// that someone iterates on count.

#include <array>
#include <cstdint>
#include <deque>
#include <limits>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <tuple>
#include <vector>

#include "model/errors.h"
#include "runtime/messages.h"
#include "runtime/restart_point.h"
#include "runtime/scenario.h"

namespace kneecosim {

/// Cubic Hermite interpolation on [t0, t0 + h] of values p0, p1 with slopes m0, m1: the value and
/// its derivative at t. Reproduces cubics exactly.
struct HermiteValue {
  double value;
  double rate;
};
/// Inline: the right-hand sides call it several times per evaluation, and most read the value
/// only.
inline HermiteValue CubicHermite(double t0, double h, double p0, double m0, double p1, double m1,
                                 double t) {
  const double s = (t - t0) / h;
  const double s2 = s * s;
  const double s3 = s2 * s;
  const double value = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * h * m0 +
                       (-2 * s3 + 3 * s2) * p1 + (s3 - s2) * h * m1;
  const double rate = ((6 * s2 - 6 * s) * p0 + (-6 * s2 + 6 * s) * p1) / h +
                      (3 * s2 - 4 * s + 1) * m0 + (3 * s2 - 2 * s) * m1;
  return {value, rate};
}

/// The steps of one window: its points are first_step (the start, converged) .. last_step.
struct WindowSpan {
  std::int64_t index = 0;
  std::int64_t first_step = 0;
  std::int64_t last_step = 0;
};
/// Window `index` of the scenario (the last one may be shorter).
WindowSpan WindowAt(const Scenario& scenario, std::int64_t index);

/// Which links of the three participants a window iterates, from the scenario alone, so that
/// every participant and the recorder agree without a message.
class CouplingPlan {
 public:
  explicit CouplingPlan(const Scenario& scenario);

  /// k != 0 or d != 0: the knees and the crank read each other.
  bool crank_coupled() const { return crank_coupled_; }
  /// The right leg reads left-leg samples of the window being iterated (waveform, W > tau / h).
  bool delay_iterated() const { return delay_iterated_; }

  /// The roles whose samples `role` reads.
  const std::vector<Role>& InputRoles(Role role) const { return inputs_[Index(role)]; }
  /// The roles whose samples of the window being iterated `role` reads (empty for Jacobi).
  const std::vector<Role>& IteratedInputRoles(Role role) const { return iterated_[Index(role)]; }
  /// True if `role` reads samples of the window being iterated: it iterates with the window.
  /// Otherwise its iteration 1 is final (and it publishes no other).
  bool Iterates(Role role) const { return !iterated_[Index(role)].empty(); }
  /// True if some role iterates on `role`'s outputs: its residual decides the window.
  bool ResidualCounts(Role role) const { return counts_[Index(role)]; }
  /// The roles whose waveforms `role` must receive: its inputs, and, if it reads any, every role
  /// whose residual counts (to take the same convergence decision).
  std::vector<Role> HeardRoles(Role role) const;

  /// Largest |change| between two samples of one role in the fields its consumers iterate on.
  double Residual(const Sample& now, const Sample& before) const;

 private:
  static std::size_t Index(Role role) { return static_cast<std::size_t>(role); }
  bool crank_coupled_ = false;
  bool delay_iterated_ = false;
  std::array<std::vector<Role>, 3> inputs_, iterated_;
  std::array<bool, 3> counts_{};
};

/// max(a, b), NaN if either is NaN: a NaN residual never passes the tolerance.
double LargerResidual(double a, double b);

/// The guess for a producer's samples over a window (iteration 0): extrapolated from its
/// sample at the window start at constant second derivative (the left leg's T at constant
/// dT/dt). Steps first + 1 .. last.
std::vector<Sample> GuessWaveform(const Sample& start, const WindowSpan& span,
                                  const Scenario& scenario);

/// The outcome of a window so far.
struct WindowDecision {
  enum class State { kPending, kConverged, kFailed };
  State state = State::kPending;
  /// Converged or failed: the iteration; pending: the first iteration whose residuals are not
  /// all in yet.
  int iteration = 1;
  /// Failed before cosim.max_iterations: the residuals stopped falling (WindowStalled).
  bool stalled = false;
};

/// A window's iteration has stopped converging: its largest residual did not halve in each of
/// the last two iterations although it had already fallen below kStallFraction of the largest
/// one of the window. Before that a long or stiffly coupled window may stagnate and then
/// converge (waveform relaxation converges superlinearly, after a hump): the fraction keeps
/// those. After it, more iterations do not help: the outputs carry noise above the tolerance.
/// `residuals[i]`: the largest counted residual of iteration i + 1.
inline constexpr double kStallFraction = 1e-3;
bool WindowStalled(std::span<const double> residuals);

/// Every waveform a participant (or the recorder) has received, and the converged samples by
/// (role, step). Waveforms of a role that does not iterate are converged on arrival; those of
/// the others once their window is decided.
class WaveformStore {
 public:
  WaveformStore(const Scenario& scenario, const CouplingPlan& plan);

  /// Adds a waveform; false (and nothing changes) if that (role, window, iteration) is in.
  /// Settles every window that can now be decided, in order.
  bool Insert(const Waveform& waveform);

  /// The waveform of (role, window, iteration), or null.
  const Waveform* Find(Role role, std::int64_t window, int iteration) const;
  /// The waveform of `role` a consumer reads in iteration `iteration` of `window` (the one
  /// of iteration - 1, or iteration 1 for a role that does not iterate); null for iteration 1
  /// (the guess) or if it has not arrived.
  const Waveform* Previous(Role role, std::int64_t window, int iteration) const;

  /// The decision on `window` from the residuals received so far.
  WindowDecision Decide(std::int64_t window) const;
  /// Throws ConvergenceError if `window` failed: it stalled (naming its residual history and
  /// a tolerance that works) or took cosim.max_iterations.
  void ThrowIfFailed(std::int64_t window) const;
  /// The largest counted residual of each of iterations 1 .. `iterations` of `window` (0 where
  /// nothing is in).
  std::vector<double> ResidualHistory(std::int64_t window, int iterations) const;

  /// The converged sample of (role, step), or null.
  const Sample* Converged(Role role, std::int64_t step) const;
  /// Windows decided (and settled) so far: 0 .. settled_windows() - 1.
  std::int64_t settled_windows() const { return settled_windows_; }
  /// The iteration window `window` (settled) converged at.
  int ConvergedIteration(std::int64_t window) const;
  /// The largest counted residual of the iteration `window` converged at.
  double AcceptedResidual(std::int64_t window) const;

  /// Drops converged samples before `step` and waveforms of windows before `window`.
  void DiscardBefore(std::int64_t step, std::int64_t window);

  /// Forgets everything and holds the restart point's samples as converged, windows before its
  /// window as settled: the store of a run going on from `point`.
  void Reset(const RestartPoint& point);
  /// The restart point at the start of `window` from the converged samples held: every role's
  /// samples of steps start - tau/h - 2 .. start. Throws ProtocolError if a role's sample at
  /// the window start is missing.
  RestartPoint Collect(std::int64_t window) const;

 private:
  using WaveformKey = std::tuple<Role, std::int64_t, int>;
  void Settle();
  void Converge(const Waveform& waveform);

  const Scenario& scenario_;
  const CouplingPlan& plan_;
  std::map<WaveformKey, Waveform> waveforms_;
  /// Converged samples of one role, indexed by step - base (steps arrive mostly in order: a
  /// deque, not a map; references stay valid while samples are added at the back).
  struct RoleSamples {
    std::int64_t base = std::numeric_limits<std::int64_t>::min();
    std::deque<std::optional<Sample>> items;
  };
  std::array<RoleSamples, 3> converged_;
  std::map<std::int64_t, std::pair<int, double>> decided_;  ///< window -> iteration, residual
  std::int64_t settled_windows_ = 0;
  std::int64_t newest_window_ = -1;      ///< the newest window of a waveform inserted
  std::int64_t discarded_windows_ = -1;  ///< waveforms of windows before it are not kept
  std::int64_t discarded_steps_ = std::numeric_limits<std::int64_t>::min();  ///< nor samples
  static constexpr std::int64_t kDecisionsKept = 4096;
};

/// The inputs one participant reads while it integrates one iteration of one window: a sample
/// of (role, step) resolves to a converged one (steps <= the window start), the producer's
/// waveform of the previous iteration, or the guess. Throws ProtocolError naming a missing one.
class WindowInputs {
 public:
  WindowInputs(const WaveformStore& store, const Scenario& scenario, const CouplingPlan& plan,
               Role reader, const WindowSpan& span, int iteration);
  const WindowSpan& span() const { return span_; }
  int iteration() const { return iteration_; }
  const Sample& Point(Role role, std::int64_t step) const;
  const LegState& Leg(Role role, std::int64_t step) const;
  const CrankState& Crank(std::int64_t step) const;

 private:
  const WaveformStore& store_;
  const Scenario& scenario_;
  WindowSpan span_;
  int iteration_;
  /// Per role: the window's samples first + 1 .. last this iteration reads (null: converged).
  std::array<std::vector<const Sample*>, 3> window_points_;
  std::array<std::vector<Sample>, 3> guesses_;
};

/// "window 3 (t = 0.3 to 0.4 s, steps 300 to 400)".
std::string DescribeWindow(const Scenario& scenario, const WindowSpan& span);

}  // namespace kneecosim
