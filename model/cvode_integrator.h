#pragma once
/// @file
/// RAII wrapper of SUNDIALS 6.4 CVODE for small non-stiff ODE systems y' = f(t, y).
///
/// Every SUNDIALS call is checked; a failing one throws SolverError naming the call and its flag.
/// The right-hand side may throw: the exception is stored inside the C callback (never thrown
/// through it), the callback returns -1, and the exception is rethrown once CVode returns.
/// CVODE's messages are never printed: the last one is kept and added to the SolverError. A
/// warning during a step (e.g. "t + h = t": the step size underflowed and CVODE "continues
/// anyway" without advancing) is treated as a failure: such a state is never handed back.
/// Adams-Moulton with the fixed-point nonlinear solver: the problems here are not stiff, and it is
/// about twice as fast as BDF with a dense linear solver on a 1 ms macro step.

#include <cvode/cvode.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_nonlinearsolver.h>
#include <sundials/sundials_nvector.h>

#include <exception>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace kneecosim::model {

/// f(t, y, ydot): fills ydot (same size as y).
using OdeRightHandSide =
    std::function<void(double t, std::span<const double> y, std::span<double> ydot)>;

/// Tolerances of one solve (default rtol = 1e-10, atol = 1e-12: docs/model.md#co-simulation-semantics).
struct IntegratorTolerances {
  double relative = 1e-10;
  double absolute = 1e-12;
};

/// One CVODE solver instance and all the SUNDIALS objects it owns.
class CvodeIntegrator {
 public:
  /// `name` identifies the owner in error messages (e.g. "left_leg").
  CvodeIntegrator(std::string name, std::size_t dimension, OdeRightHandSide rhs,
                  IntegratorTolerances tolerances);
  ~CvodeIntegrator();
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  /// Restarts the solver at (t0, y0): use it wherever an input jumps (every macro step).
  void Reinitialize(double t0, std::span<const double> y0);

  /// Integrates to exactly t_end with CVodeSetStopTime and returns the state there.
  std::span<const double> AdvanceTo(double t_end);

  /// Sets the time CVODE must not step past (cleared once reached): the end of a window.
  void SetStopTime(double t_stop);

  /// Integrates towards t_out without setting a stop time (CV_NORMAL: the result is interpolated).
  std::span<const double> AdvanceToInterpolated(double t_out);

  /// Current state (after the last Reinitialize or Advance).
  std::span<const double> state() const { return state_copy_; }

  /// Internal steps taken since construction.
  long internal_steps() const;

 private:
  static int RhsCallback(double t, N_Vector y, N_Vector ydot, void* user_data);
  static void ErrorHandler(int error_code, const char* module, const char* function, char* message,
                           void* user_data);
  void Check(int flag, const char* call) const;
  std::span<const double> Advance(double t_out);

  std::string name_;
  std::size_t dimension_;
  OdeRightHandSide rhs_;
  SUNContext context_ = nullptr;
  N_Vector y_ = nullptr;
  SUNNonlinearSolver nonlinear_solver_ = nullptr;
  void* cvode_memory_ = nullptr;
  std::exception_ptr rhs_exception_;
  std::string last_solver_message_;  ///< CVODE's own words, added to SolverError messages
  bool warned_ = false;              ///< CVODE warned during the current Advance
  std::vector<double> state_copy_;
  double time_ = 0.0;
};

}  // namespace kneecosim::model
