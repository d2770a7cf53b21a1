#include "runtime/window_solver.h"

#include "runtime/participant.h"

namespace kneecosim {

WindowSolver::WindowSolver(Role role, std::size_t dimension, model::OdeRightHandSide rhs,
                           const Scenario& scenario)
    : role_(role), scenario_(scenario) {
  if (scenario.cosim.scheme == CosimScheme::kJacobi) {
    cvode_ = std::make_unique<model::CvodeIntegrator>(RoleName(role), dimension, std::move(rhs),
                                                      scenario.cosim.tolerances);
  } else {
    one_step_ = std::make_unique<model::OneStepIntegrator>(
        RoleName(role), dimension, std::move(rhs), scenario.cosim.tolerances,
        kMaxStepMacroSteps * scenario.cosim.step_s);
  }
}

void WindowSolver::Integrate(const WindowSpan& span, int iteration, std::span<const double> y0,
                             const OnPoint& on_point) {
  if (cvode_) {
    cvode_->Reinitialize(scenario_.TimeAt(span.first_step), y0);
    cvode_->SetStopTime(scenario_.TimeAt(span.last_step));
    for (std::int64_t step = span.first_step + 1; step <= span.last_step; ++step) {
      const double t = scenario_.TimeAt(step);
      const auto y = cvode_->AdvanceToInterpolated(t);
      CheckFiniteState(role_, step, t, y);
      on_point(step, y);
    }
    return;
  }
  times_.clear();
  for (std::int64_t step = span.first_step + 1; step <= span.last_step; ++step) {
    times_.push_back(scenario_.TimeAt(step));
  }
  const model::StepPlan plan = iteration <= 1 ? model::StepPlan::kChoose : model::StepPlan::kReplay;
  one_step_->Run(scenario_.TimeAt(span.first_step), y0, times_, plan, scenario_.cosim.step_s,
                 [&](std::size_t index, std::span<const double> y) {
                   const std::int64_t step = span.first_step + 1 + static_cast<std::int64_t>(index);
                   CheckFiniteState(role_, step, times_[index], y);
                   on_point(step, y);
                 });
}

long WindowSolver::steps_taken() const {
  return cvode_ ? cvode_->internal_steps() : one_step_->steps_taken();
}

}  // namespace kneecosim
