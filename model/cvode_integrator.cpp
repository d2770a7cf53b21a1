#include "model/cvode_integrator.h"

#include <nvector/nvector_serial.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "model/errors.h"

namespace kneecosim::model {

CvodeIntegrator::CvodeIntegrator(std::string name, std::size_t dimension, OdeRightHandSide rhs,
                                 IntegratorTolerances tolerances)
    : name_(std::move(name)), dimension_(dimension), rhs_(std::move(rhs)), state_copy_(dimension) {
  Check(SUNContext_Create(nullptr, &context_), "SUNContext_Create");
  y_ = N_VNew_Serial(static_cast<sunindextype>(dimension_), context_);
  if (y_ == nullptr) throw SolverError(name_ + ": N_VNew_Serial returned null");
  N_VConst(0.0, y_);
  cvode_memory_ = CVodeCreate(CV_ADAMS, context_);
  if (cvode_memory_ == nullptr) throw SolverError(name_ + ": CVodeCreate returned null");
  Check(CVodeInit(cvode_memory_, &CvodeIntegrator::RhsCallback, 0.0, y_), "CVodeInit");
  Check(CVodeSetUserData(cvode_memory_, this), "CVodeSetUserData");
  Check(CVodeSetErrHandlerFn(cvode_memory_, &CvodeIntegrator::ErrorHandler, this),
        "CVodeSetErrHandlerFn");
  Check(CVodeSStolerances(cvode_memory_, tolerances.relative, tolerances.absolute),
        "CVodeSStolerances");
  nonlinear_solver_ = SUNNonlinSol_FixedPoint(y_, 0, context_);
  if (nonlinear_solver_ == nullptr)
    throw SolverError(name_ + ": SUNNonlinSol_FixedPoint returned null");
  Check(CVodeSetNonlinearSolver(cvode_memory_, nonlinear_solver_), "CVodeSetNonlinearSolver");
  Check(CVodeSetMaxNumSteps(cvode_memory_, 1000000), "CVodeSetMaxNumSteps");
}

CvodeIntegrator::~CvodeIntegrator() {
  if (cvode_memory_ != nullptr) CVodeFree(&cvode_memory_);
  if (nonlinear_solver_ != nullptr) SUNNonlinSolFree(nonlinear_solver_);
  if (y_ != nullptr) N_VDestroy(y_);
  if (context_ != nullptr) SUNContext_Free(&context_);
}

void CvodeIntegrator::Check(int flag, const char* call) const {
  if (flag >= 0) return;
  ThrowSolverCallError(name_, call, flag, CVodeGetReturnFlagName(flag), time_,
                       last_solver_message_);
}

void CvodeIntegrator::ErrorHandler(int error_code, const char*, const char* function, char* message,
                                   void* user_data) {
  auto* self = static_cast<CvodeIntegrator*>(user_data);
  if (error_code == CV_WARNING) self->warned_ = true;
  std::string text = std::string(function) + ": " + message;
  std::replace(text.begin(), text.end(), '\n', ' ');
  self->last_solver_message_ = std::move(text);
}

int CvodeIntegrator::RhsCallback(double t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* self = static_cast<CvodeIntegrator*>(user_data);
  try {
    self->rhs_(t, std::span<const double>(N_VGetArrayPointer(y), self->dimension_),
               std::span<double>(N_VGetArrayPointer(ydot), self->dimension_));
    return 0;
  } catch (...) {
    self->rhs_exception_ = std::current_exception();
    return -1;
  }
}

void CvodeIntegrator::Reinitialize(double t0, std::span<const double> y0) {
  if (y0.size() != dimension_) throw SolverError(name_ + ": Reinitialize with a wrong-sized state");
  std::copy(y0.begin(), y0.end(), N_VGetArrayPointer(y_));
  std::copy(y0.begin(), y0.end(), state_copy_.begin());
  time_ = t0;
  Check(CVodeReInit(cvode_memory_, t0, y_), "CVodeReInit");
}

std::span<const double> CvodeIntegrator::Advance(double t_out) {
  double t_reached = time_;
  warned_ = false;
  const int flag = CVode(cvode_memory_, t_out, y_, &t_reached, CV_NORMAL);
  if (rhs_exception_) {
    std::exception_ptr stored = rhs_exception_;
    rhs_exception_ = nullptr;
    std::rethrow_exception(stored);
  }
  Check(flag, "CVode");
  if (t_reached != t_out || warned_) {
    std::ostringstream message;
    message << name_ << ": CVode failed between t = " << time_ << " and " << t_out;
    if (!last_solver_message_.empty()) message << ": " << last_solver_message_;
    throw SolverError(message.str());
  }
  last_solver_message_.clear();
  time_ = t_reached;
  const double* data = N_VGetArrayPointer(y_);
  std::copy(data, data + dimension_, state_copy_.begin());
  return state_copy_;
}

std::span<const double> CvodeIntegrator::AdvanceTo(double t_end) {
  Check(CVodeSetStopTime(cvode_memory_, t_end), "CVodeSetStopTime");
  return Advance(t_end);
}

void CvodeIntegrator::SetStopTime(double t_stop) {
  Check(CVodeSetStopTime(cvode_memory_, t_stop), "CVodeSetStopTime");
}

std::span<const double> CvodeIntegrator::AdvanceToInterpolated(double t_out) {
  return Advance(t_out);
}

long CvodeIntegrator::internal_steps() const {
  long steps = 0;
  CVodeGetNumSteps(cvode_memory_, &steps);
  return steps;
}

}  // namespace kneecosim::model
