#pragma once
/// @file
/// Left leg (quadriceps extension):  J q_L'' + a q_L' + b q_L^3 = c T(t, x) + u_L
/// u_L = k (q_ref_L - q_L) + d (q_ref_L' - q_L'), q_ref_L from the crank's step-k sample.
/// Publishes T(t_k) and dT/dt(t_k) with its state every step, and the history T(t_j), j < 0,
/// for the first tau/h steps before t = 0, which the right leg's delayed drive reads.

#include "model/cvode_integrator.h"
#include "runtime/participant.h"

namespace kneecosim {

class LeftLegParticipant final : public Participant {
 public:
  explicit LeftLegParticipant(const Scenario& scenario);
  Role role() const override { return Role::kLeftLeg; }
  std::vector<Sample> Initialize(const InputStore& inputs) override;
  std::vector<InputKey> RequiredInputs(std::int64_t step) const override;
  std::vector<Sample> Step(std::int64_t step, const InputStore& inputs) override;

 private:
  LegState MakeSample(std::int64_t step, double q, double qdot) const;

  Scenario scenario_;
  PedalCoupling pedal_;  ///< the input of the step being integrated, read by the RHS
  model::CvodeIntegrator integrator_;
};

}  // namespace kneecosim
