#include "model/one_step_integrator.h"

#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>

#include "model/errors.h"

namespace kneecosim::model {

OneStepIntegrator::OneStepIntegrator(std::string name, std::size_t dimension, OdeRightHandSide rhs,
                                     IntegratorTolerances tolerances, double max_step_s,
                                     ErkMethod method)
    : name_(std::move(name)),
      dimension_(dimension),
      rhs_(std::move(rhs)),
      tolerances_(tolerances),
      last_rhs_y_(dimension),
      last_rhs_ydot_(dimension) {
  Check(SUNContext_Create(nullptr, &context_), "SUNContext_Create");
  y_ = N_VNew_Serial(static_cast<sunindextype>(dimension_), context_);
  dense_ = N_VNew_Serial(static_cast<sunindextype>(dimension_), context_);
  if (y_ == nullptr || dense_ == nullptr)
    throw SolverError(name_ + ": N_VNew_Serial returned null");
  N_VConst(0.0, y_);
  // The fused vector operations: one loop for a linear combination of the stages (ARKODE clones
  // its vectors from y_, and the unfused fallback costs a call per term: with two or six
  // components, the call overhead is the cost).
  Check(N_VEnableFusedOps_Serial(y_, SUNTRUE), "N_VEnableFusedOps_Serial");
  Check(N_VEnableFusedOps_Serial(dense_, SUNTRUE), "N_VEnableFusedOps_Serial");
  arkode_memory_ = ERKStepCreate(&OneStepIntegrator::RhsCallback, 0.0, y_, context_);
  if (arkode_memory_ == nullptr) throw SolverError(name_ + ": ERKStepCreate returned null");
  Check(ERKStepSetUserData(arkode_memory_, this), "ERKStepSetUserData");
  Check(ERKStepSetErrHandlerFn(arkode_memory_, &OneStepIntegrator::ErrorHandler, this),
        "ERKStepSetErrHandlerFn");
  Check(ERKStepSetTableNum(arkode_memory_, method == ErkMethod::kFehlberg8
                                               ? ARKODE_FEHLBERG_13_7_8
                                               : ARKODE_DORMAND_PRINCE_7_4_5),
        "ERKStepSetTableNum");
  Check(ERKStepSStolerances(arkode_memory_, tolerances.relative, tolerances.absolute),
        "ERKStepSStolerances");
  Check(ERKStepSetMaxNumSteps(arkode_memory_, 1000000), "ERKStepSetMaxNumSteps");
  if (max_step_s > 0.0) Check(ERKStepSetMaxStep(arkode_memory_, max_step_s), "ERKStepSetMaxStep");
}

OneStepIntegrator::~OneStepIntegrator() {
  if (arkode_memory_ != nullptr) ERKStepFree(&arkode_memory_);
  if (dense_ != nullptr) N_VDestroy(dense_);
  if (y_ != nullptr) N_VDestroy(y_);
  if (context_ != nullptr) SUNContext_Free(&context_);
}

void OneStepIntegrator::Check(int flag, const char* call) const {
  if (flag >= 0) return;
  ThrowSolverCallError(name_, call, flag, ERKStepGetReturnFlagName(flag), time_,
                       last_solver_message_);
}

void OneStepIntegrator::ErrorHandler(int error_code, const char*, const char* function,
                                     char* message, void* user_data) {
  auto* self = static_cast<OneStepIntegrator*>(user_data);
  if (error_code == ARK_WARNING) self->warned_ = true;
  std::string text = std::string(function) + ": " + message;
  std::replace(text.begin(), text.end(), '\n', ' ');
  self->last_solver_message_ = std::move(text);
}

int OneStepIntegrator::RhsCallback(double t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* self = static_cast<OneStepIntegrator*>(user_data);
  const double* state = N_VGetArrayPointer(y);
  double* rate = N_VGetArrayPointer(ydot);
  // ARKODE 6.4's degree-4 dense output evaluates the right-hand side at (t_new - h/3, its cubic
  // interpolant there) on every call, the same point for every macro point inside a step: the
  // last evaluation is kept and handed back for the same (t, y), bit for bit. Within a run the
  // right-hand side is a function of (t, y) alone (its inputs are bound before the run).
  if (self->last_rhs_valid_ && t == self->last_rhs_t_ &&
      std::equal(state, state + self->dimension_, self->last_rhs_y_.begin())) {
    std::copy(self->last_rhs_ydot_.begin(), self->last_rhs_ydot_.end(), rate);
    return 0;
  }
  try {
    self->rhs_(t, std::span<const double>(state, self->dimension_),
               std::span<double>(rate, self->dimension_));
    self->last_rhs_t_ = t;
    std::copy(state, state + self->dimension_, self->last_rhs_y_.begin());
    std::copy(rate, rate + self->dimension_, self->last_rhs_ydot_.begin());
    self->last_rhs_valid_ = true;
    return 0;
  } catch (...) {
    self->rhs_exception_ = std::current_exception();
    return -1;
  }
}

void OneStepIntegrator::RethrowRhs() {
  if (!rhs_exception_) return;
  std::exception_ptr stored = rhs_exception_;
  rhs_exception_ = nullptr;
  std::rethrow_exception(stored);
}

void OneStepIntegrator::Run(double t0, std::span<const double> y0,
                            std::span<const double> output_times, StepPlan plan,
                            double initial_step_s, const OnPoint& on_point) {
  if (y0.size() != dimension_) throw SolverError(name_ + ": Run with a wrong-sized state");
  if (output_times.empty() || !(output_times.front() > t0)) {
    throw SolverError(name_ + ": Run needs output times after its start");
  }
  const double t_end = output_times.back();
  if (plan == StepPlan::kReplay &&
      (steps_.empty() || steps_from_s_ != t0 || steps_to_s_ != t_end)) {
    std::ostringstream message;
    message << name_ << ": no steps recorded for a replay from t = " << t0 << " to " << t_end;
    throw SolverError(message.str());
  }
  std::copy(y0.begin(), y0.end(), N_VGetArrayPointer(y_));
  time_ = t0;
  last_rhs_valid_ = false;  // the inputs the right-hand side reads may have changed
  last_solver_message_.clear();
  // ReInit, not ERKStepReset: a reset keeps the step counter and the controller's error and
  // step history, so that a run would choose other steps after earlier runs than in a fresh
  // process (a restarted participant): every run starts from nothing but (t0, y0).
  rhs_evaluations_before_ += CurrentRhsEvaluations();
  Check(ERKStepReInit(arkode_memory_, &OneStepIntegrator::RhsCallback, t0, y_), "ERKStepReInit");
  if (plan == StepPlan::kChoose) {
    Check(ERKStepSetFixedStep(arkode_memory_, 0.0), "ERKStepSetFixedStep");
    Check(ERKStepSetInitStep(arkode_memory_, initial_step_s), "ERKStepSetInitStep");
    steps_.clear();
    steps_to_s_ = -1.0;  // valid again only once this run has ended
  }
  Check(ERKStepSetStopTime(arkode_memory_, t_end), "ERKStepSetStopTime");

  std::size_t next_output = 0;
  std::size_t next_step = 0;
  const double* state = N_VGetArrayPointer(y_);
  while (next_output < output_times.size()) {
    if (plan == StepPlan::kReplay) {
      if (next_step == steps_.size()) {
        throw SolverError(name_ + ": the recorded steps end before the run's end time");
      }
      Check(ERKStepSetFixedStep(arkode_memory_, steps_[next_step++]), "ERKStepSetFixedStep");
    }
    double t_reached = time_;
    warned_ = false;
    const int flag = ERKStepEvolve(arkode_memory_, t_end, y_, &t_reached, ARK_ONE_STEP);
    RethrowRhs();
    if (flag < 0 || warned_) {
      // A warning too (e.g. "t + h = t": the step underflowed): such a state is never handed
      // back.
      char* flag_name = ERKStepGetReturnFlagName(flag);
      std::ostringstream message;
      message << name_ << ": ERKStep failed between t = " << t0 << " and " << t_end << " ("
              << (flag < 0 && flag_name != nullptr ? flag_name : "warning") << ")";
      free(flag_name);
      if (!last_solver_message_.empty()) message << ": " << last_solver_message_;
      throw SolverError(message.str());
    }
    ++steps_taken_;
    if (plan == StepPlan::kChoose) {
      double step = 0.0;
      Check(ERKStepGetLastStep(arkode_memory_, &step), "ERKStepGetLastStep");
      steps_.push_back(step);
    }
    time_ = t_reached;
    for (; next_output < output_times.size() && output_times[next_output] <= t_reached;
         ++next_output) {
      if (output_times[next_output] == t_reached) {
        on_point(next_output, std::span<const double>(state, dimension_));
      } else {
        Check(ERKStepGetDky(arkode_memory_, output_times[next_output], 0, dense_), "ERKStepGetDky");
        on_point(next_output, std::span<const double>(N_VGetArrayPointer(dense_), dimension_));
      }
    }
    if (flag == ARK_TSTOP_RETURN) break;
  }
  if (next_output != output_times.size() || time_ != t_end) {
    std::ostringstream message;
    message << name_ << ": ERKStep stopped at t = " << time_ << " before " << t_end;
    throw SolverError(message.str());
  }
  if (plan == StepPlan::kChoose) {
    steps_from_s_ = t0;
    steps_to_s_ = t_end;
  } else if (next_step != steps_.size()) {
    throw SolverError(name_ + ": the run ended before its recorded steps did");
  }
}

long OneStepIntegrator::CurrentRhsEvaluations() const {
  long evaluations = 0;
  ERKStepGetNumRhsEvals(arkode_memory_, &evaluations);
  return evaluations;
}

long OneStepIntegrator::rhs_evaluations() const {
  return rhs_evaluations_before_ + CurrentRhsEvaluations();
}

}  // namespace kneecosim::model
