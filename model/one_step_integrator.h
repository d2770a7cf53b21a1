#pragma once
/// @file
/// RAII wrapper of SUNDIALS 6.4 ARKODE ERKStep (explicit Runge-Kutta, Dormand-Prince 5(4) unless
/// told otherwise) for
/// small non-stiff ODE systems y' = f(t, y), whose step sequence can be frozen.
///
/// Why (docs/waveform.md, "The window's integrator"): a waveform iteration integrates the same
/// window again and again with inputs that change less and less. An integrator that re-chooses
/// its steps (and, for CVODE, its order) in every run turns a change of 1e-15 in an input into a
/// jump of the output at the level of its own error, rtol x |y|: the iteration then stalls at
/// that noise. Here a run either *chooses* its steps by ERKStep's error control at rtol / atol
/// (a window's first iteration) and records them, or *replays* the recorded steps unchanged
/// (its later iterations): the output is then a smooth, deterministic function of the inputs,
/// and the iteration contracts to round-off. A one-step method has no history, so a replay
/// from the same start is exact.
///
/// Every SUNDIALS call is checked; a failing one throws SolverError naming the call and its
/// flag. The right-hand side may throw: the exception is stored inside the C callback (never
/// thrown through it), the callback returns -1, and it is rethrown once ERKStepEvolve returns.
/// A warning during a step (e.g. "t + h = t") is a failure too: such a state is never handed
/// back.

#include <sundials/sundials_context.h>
#include <sundials/sundials_nvector.h>

#include <exception>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "model/cvode_integrator.h"

namespace kneecosim::model {

/// How a run picks its steps.
enum class StepPlan {
  kChoose,  ///< by error control at rtol / atol; the accepted steps are recorded
  kReplay,  ///< exactly the steps recorded by the last kChoose run (fixed steps)
};

/// The explicit Runge-Kutta pair (ARKODE's Butcher tables).
enum class ErkMethod {
  kDormandPrince5,  ///< Dormand-Prince 7-4-5: the window integrator
  kFehlberg8,       ///< Fehlberg 13-7-8: the tight reference (runtime/monolithic.h)
};

/// One ERKStep instance and all the SUNDIALS objects it owns.
class OneStepIntegrator {
 public:
  /// on_point(i, y): the state at output time i of a run (after checking nothing).
  using OnPoint = std::function<void(std::size_t index, std::span<const double> y)>;

  /// `name` identifies the owner in error messages (e.g. "left_leg"); no step is longer than
  /// `max_step_s` (0: no bound).
  OneStepIntegrator(std::string name, std::size_t dimension, OdeRightHandSide rhs,
                    IntegratorTolerances tolerances, double max_step_s = 0.0,
                    ErkMethod method = ErkMethod::kDormandPrince5);
  ~OneStepIntegrator();
  OneStepIntegrator(const OneStepIntegrator&) = delete;
  OneStepIntegrator& operator=(const OneStepIntegrator&) = delete;

  /// Integrates from (t0, y0) to output_times.back() and calls on_point at every output time
  /// (strictly increasing, all > t0), the state there by the method's dense output; the run
  /// stops exactly at the last one. kChoose starts with `initial_step_s` and records the steps;
  /// kReplay takes the steps of the last kChoose run, which must have had the same t0 and end
  /// (else SolverError).
  void Run(double t0, std::span<const double> y0, std::span<const double> output_times,
           StepPlan plan, double initial_step_s, const OnPoint& on_point);

  /// The steps of the last kChoose run, in order (the last one ends at its end time).
  const std::vector<double>& steps() const { return steps_; }
  /// Steps taken since construction (both plans), and right-hand side evaluations.
  long steps_taken() const { return steps_taken_; }
  long rhs_evaluations() const;

 private:
  static int RhsCallback(double t, N_Vector y, N_Vector ydot, void* user_data);
  static void ErrorHandler(int error_code, const char* module, const char* function, char* message,
                           void* user_data);
  void Check(int flag, const char* call) const;
  void RethrowRhs();
  long CurrentRhsEvaluations() const;  ///< since the last ReInit

  std::string name_;
  std::size_t dimension_;
  OdeRightHandSide rhs_;
  IntegratorTolerances tolerances_;
  SUNContext context_ = nullptr;
  N_Vector y_ = nullptr;
  N_Vector dense_ = nullptr;
  void* arkode_memory_ = nullptr;
  std::exception_ptr rhs_exception_;
  std::string last_solver_message_;  ///< ARKODE's own words, added to SolverError messages
  bool warned_ = false;              ///< ARKODE warned during the current step
  std::vector<double> steps_;        ///< of the last kChoose run
  double steps_from_s_ = 0.0, steps_to_s_ = -1.0;  ///< its start and end
  double time_ = 0.0;
  long steps_taken_ = 0;
  long rhs_evaluations_before_ = 0;  ///< before the last ReInit
};

}  // namespace kneecosim::model
