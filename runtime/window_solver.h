#pragma once
/// @file
/// The integrator of one participant's windows (docs/waveform.md, "The window's integrator").
///
/// - Waveform iteration: SUNDIALS ARKODE ERKStep, Dormand-Prince 5(4), at the scenario's
///   rtol / atol, no step longer than kMaxStepMacroSteps macro steps. A window's first
///   iteration chooses its steps by error control and records them; its later iterations replay
///   exactly those steps, so that the window's outputs are a smooth, deterministic function of
///   its inputs and the iteration contracts to round-off. The steps depend only on the window's
///   start and its first iteration's inputs: a restart at the window start (a rollback, a
///   resume) chooses the same ones. The macro points inside a step are ERKStep's dense output.
/// - Jacobi (one macro step per window, one iteration): CVODE re-initialised every step, the
///   scheme's bytes since it was first written.

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "model/cvode_integrator.h"
#include "model/one_step_integrator.h"
#include "runtime/messages.h"
#include "runtime/scenario.h"
#include "runtime/waveform.h"

namespace kneecosim {

/// The longest step of a window's integration, in macro steps. Neither the dense output between
/// a step's ends (a degree-4 Hermite interpolant, error O(H^5)) nor the inputs' cubic Hermite
/// pieces, which join at every macro point with a jump in their second derivative, are seen by
/// the error control of the first iteration (its inputs are the smooth guess): the bound keeps
/// both below the step error. Measured (docs/waveform.md): unbounded, the pedaling error at the
/// default rtol is 1.1e-8 and the planar map's at rtol 1e-12 is 8 times the monolithic run's;
/// at 5 macro steps 1.7e-9 and 0.5 times; at 1 (one step per macro interval) 3.2e-11 whatever
/// rtol, at 0.45 of the speed.
inline constexpr double kMaxStepMacroSteps = 5.0;

class WindowSolver {
 public:
  /// on_point(step, y): the state at macro point `step`, checked finite.
  using OnPoint = std::function<void(std::int64_t step, std::span<const double> y)>;

  /// `rhs` reads the inputs the participant binds before each Integrate.
  WindowSolver(Role role, std::size_t dimension, model::OdeRightHandSide rhs,
               const Scenario& scenario);

  /// Integrates iteration `iteration` of `span` from y0 at the window start and calls on_point
  /// at every macro point after the start. Throws NumericalError if a state is not finite.
  void Integrate(const WindowSpan& span, int iteration, std::span<const double> y0,
                 const OnPoint& on_point);

  /// Solver steps taken so far (waveform: ERKStep steps; Jacobi: CVODE internal steps).
  long steps_taken() const;

 private:
  Role role_;
  const Scenario& scenario_;
  std::unique_ptr<model::CvodeIntegrator> cvode_;       ///< Jacobi
  std::unique_ptr<model::OneStepIntegrator> one_step_;  ///< waveform
  std::vector<double> times_;  ///< the window's macro points after its start
};

}  // namespace kneecosim
