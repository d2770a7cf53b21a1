#pragma once
/// @file
/// The participant seam. A participant steps as Step(k, inputs) -> outputs: no threads, clocks or
/// I/O inside, so the same object runs on the in-process bus and in its own process over DDS and
/// gives the same bits. Its mutable state (knee or crank state, solver memory) is its own.

#include <cstdint>
#include <span>
#include <vector>

#include "model/crank.h"
#include "model/cvode_integrator.h"
#include "runtime/input_store.h"
#include "runtime/messages.h"
#include "runtime/scenario.h"

namespace kneecosim {

class Participant {
 public:
  virtual ~Participant() = default;
  virtual Role role() const = 0;

  /// Inputs needed before Initialize (the right leg needs the left leg's history sample).
  virtual std::vector<InputKey> InitialInputs() const { return {}; }
  /// Samples to publish before step 0: the state at t_0 (and the left leg's history).
  virtual std::vector<Sample> Initialize(const InputStore& inputs) = 0;

  /// Inputs needed to integrate over [t_k, t_k+1].
  virtual std::vector<InputKey> RequiredInputs(std::int64_t step) const = 0;
  /// Integrates over [t_k, t_k+1]; returns the outputs stamped k + 1.
  virtual std::vector<Sample> Step(std::int64_t step, const InputStore& inputs) = 0;
};

/// Throws NumericalError naming the role, step, time and value if any state entry is NaN or Inf.
void CheckFiniteState(Role role, std::int64_t step, double t_s, std::span<const double> state);

/// Restarts `integrator` at t_k from its current state (inputs jump at every macro step),
/// integrates to exactly t_k+1 and checks that the state is finite. Returns the state at t_k+1.
std::span<const double> AdvanceMacroStep(model::CvodeIntegrator& integrator,
                                         const Scenario& scenario, Role role, std::int64_t step);

/// The pedal reference one knee follows over [t_k, t_k+1]: q_ref and q_ref' from the crank's
/// sample k, held or (order 1) extrapolated from samples k-1 and k, and the cleat torque
/// u = k (q_ref - q) + d (q_ref' - q') they give (model/crank.h).
class PedalCoupling {
 public:
  PedalCoupling(const Scenario& scenario, model::Side side);
  /// The crank samples step `step` needs.
  std::vector<InputKey> RequiredInputs(std::int64_t step) const;
  /// Takes the inputs of step `step` from `inputs`.
  void Hold(std::int64_t step, const InputStore& inputs);
  /// u at time t for the knee state (q, q').
  double CleatTorque(double t_s, double q_rad, double qdot_rad_s) const;

 private:
  const Scenario& scenario_;
  std::size_t side_;
  int order_ = 0;
  double step_start_s_ = 0.0;
  double q_ref_now_ = 0.0, q_ref_previous_ = 0.0, q_ref_rate_now_ = 0.0, q_ref_rate_previous_ = 0.0;
};

/// The value of an exchanged signal at time t in [t_k, t_k+1]: held at its step-k value
/// (order 0) or extrapolated linearly from steps k-1 and k (order 1; held on step 0).
inline double CouplingSignal(int order, double value_now, double value_previous, double t,
                             double t_step, double step_s) {
  if (order == 0) return value_now;
  return value_now + (t - t_step) * (value_now - value_previous) / step_s;
}

}  // namespace kneecosim
