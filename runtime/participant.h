#pragma once
/// @file
/// The participant seam. A participant integrates one iteration of one window as
/// Integrate(inputs) -> its samples at the window's macro points: no threads, clocks or I/O
/// inside, so the same object runs on the in-process bus and in its own process over DDS and
/// gives the same bits. It keeps no state between calls but its solver's memory (the steps of
/// the window being iterated): its state at a window start is its own converged sample there
/// (an exact restart point, docs/design.md), and every input comes from the WindowInputs it is
/// handed.

#include <cstdint>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "model/crank.h"
#include "runtime/messages.h"
#include "runtime/scenario.h"
#include "runtime/waveform.h"

namespace kneecosim {

/// A converged sample a participant needs: (role, step).
using SampleKey = std::pair<Role, std::int64_t>;

class Participant {
 public:
  virtual ~Participant() = default;
  virtual Role role() const = 0;

  /// Converged samples Initialize reads (the right leg: the left leg's history sample -tau/h).
  virtual std::vector<SampleKey> InitialInputs() const { return {}; }
  /// The initial waveform's samples (window -1): the state at t_0 (and the left leg's history).
  virtual std::vector<Sample> Initialize(const WaveformStore& inputs) = 0;

  /// Converged samples of the other roles that any iteration of `span` reads.
  virtual std::vector<SampleKey> ConvergedInputs(const WindowSpan& span) const = 0;
  /// Integrates one iteration of one window from the participant's own converged sample at the
  /// window start: one run of its WindowSolver (runtime/window_solver.h: the steps chosen in
  /// the window's first iteration, replayed in its later ones). Returns the samples of steps
  /// first + 1 .. last.
  virtual std::vector<Sample> Integrate(const WindowInputs& inputs) = 0;
};

/// A participant that hands everything to another one: the base of wrappers that change only
/// what Integrate returns (a fault injected by `--fault`, the tests' noisy outputs).
class ForwardingParticipant : public Participant {
 public:
  explicit ForwardingParticipant(std::unique_ptr<Participant> inner) : inner_(std::move(inner)) {}
  Role role() const override { return inner_->role(); }
  std::vector<SampleKey> InitialInputs() const override { return inner_->InitialInputs(); }
  std::vector<Sample> Initialize(const WaveformStore& inputs) override {
    return inner_->Initialize(inputs);
  }
  std::vector<SampleKey> ConvergedInputs(const WindowSpan& span) const override {
    return inner_->ConvergedInputs(span);
  }
  std::vector<Sample> Integrate(const WindowInputs& inputs) override {
    return inner_->Integrate(inputs);
  }

 private:
  std::unique_ptr<Participant> inner_;
};

/// Throws NumericalError naming the role, step, time and value if any state entry is NaN or Inf.
void CheckFiniteState(Role role, std::int64_t step, double t_s, std::span<const double> state);

/// u at t = 0 on knee `side` in its initial state, from the crank's initial state in the scenario
/// (0 when the link's gain is zero): the knees' q''(0), which window 0's guess needs before any
/// crank sample has been exchanged.
double InitialCleatTorque(const Scenario& scenario, const CouplingPlan& plan, model::Side side,
                          const KneeInitial& knee);

/// The macro interval [t_j, t_j+1] of `span` that holds t (clamped to the window).
std::int64_t IntervalOf(const Scenario& scenario, const WindowSpan& span, double t_s);

/// The pedal reference one knee follows, and the cleat torque u = k (q_ref - q) + d (q_ref' - q')
/// it gives (model/crank.h). Jacobi: q_ref, q_ref' of the crank's sample k, held or (order 1)
/// extrapolated from samples k-1 and k. Waveform: theta and theta' of the crank's waveform by
/// cubic Hermite interpolation, through the pedal map; u = 0 when the link's gain is zero.
class PedalCoupling {
 public:
  PedalCoupling(const Scenario& scenario, const CouplingPlan& plan, model::Side side);
  /// The crank samples a window reads converged.
  std::vector<SampleKey> ConvergedInputs(const WindowSpan& span) const;
  /// Takes the crank's samples of one iteration of one window.
  void Bind(const WindowInputs& inputs);
  /// u at time t for the knee state (q, q').
  double CleatTorque(double t_s, double q_rad, double qdot_rad_s) const;

 private:
  const Scenario& scenario_;
  std::size_t side_;
  bool read_ = true;  ///< false: waveform with k = d = 0, u = 0
  bool jacobi_ = true;
  WindowSpan span_;
  int order_ = 0;
  double step_start_s_ = 0.0;
  double q_ref_now_ = 0.0, q_ref_previous_ = 0.0, q_ref_rate_now_ = 0.0, q_ref_rate_previous_ = 0.0;
  std::vector<std::array<double, 3>> crank_;  ///< waveform: theta, theta', theta'' per point
};

/// The knees' q and q' the crank reads (index: model::Side). Jacobi: the legs' samples k held
/// or extrapolated from k-1 and k; waveform: cubic Hermite of q (with q') and q' (with q'').
class KneeCoupling {
 public:
  KneeCoupling(const Scenario& scenario, const CouplingPlan& plan);
  std::vector<SampleKey> ConvergedInputs(const WindowSpan& span) const;
  void Bind(const WindowInputs& inputs);
  /// False when the crank reads no knee (waveform, k = d = 0).
  bool read() const { return read_; }
  /// q and q' of knee `side` at t.
  std::pair<double, double> Knee(std::size_t side, double t_s) const;

 private:
  const Scenario& scenario_;
  bool read_ = true;
  bool jacobi_ = true;
  WindowSpan span_;
  int order_ = 0;
  double step_start_s_ = 0.0;
  // Jacobi: [side][now, previous].
  std::array<std::array<double, 2>, 2> knee_q_{}, knee_qdot_{};
  // Waveform: [side] q, q', q'' per point.
  std::array<std::vector<std::array<double, 3>>, 2> knees_;
};

/// The value of an exchanged signal at time t in [t_k, t_k+1] under Jacobi: held at its step-k
/// value (order 0) or extrapolated linearly from steps k-1 and k (order 1; held on step 0).
inline double CouplingSignal(int order, double value_now, double value_previous, double t,
                             double t_step, double step_s) {
  if (order == 0) return value_now;
  return value_now + (t - t_step) * (value_now - value_previous) / step_s;
}

}  // namespace kneecosim
