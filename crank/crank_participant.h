#pragma once
/// @file
/// Crank participant:  I theta'' + d_c theta' = - sum_i u_i dq_ref_i/dtheta  (model/crank.h),
/// with the knees' q_i, q_i' from their step-k samples held (or extrapolated) over the step.
/// Publishes theta, theta' and each knee's reference q_ref_i, q_ref_i' every step.

#include "model/cvode_integrator.h"
#include "runtime/participant.h"

namespace kneecosim {

class CrankParticipant final : public Participant {
 public:
  explicit CrankParticipant(const Scenario& scenario);
  Role role() const override { return Role::kCrank; }
  std::vector<Sample> Initialize(const InputStore& inputs) override;
  std::vector<InputKey> RequiredInputs(std::int64_t step) const override;
  std::vector<Sample> Step(std::int64_t step, const InputStore& inputs) override;

 private:
  CrankState MakeSample(std::int64_t step, double theta, double omega) const;

  Scenario scenario_;
  model::CvodeIntegrator integrator_;
  // Knee signals of the step being integrated, [side][now, previous], read by the RHS.
  std::array<std::array<double, 2>, 2> knee_q_{}, knee_qdot_{};
  double step_start_s_ = 0.0;
  int order_ = 0;
};

}  // namespace kneecosim
