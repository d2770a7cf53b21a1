#pragma once
/// @file
/// Crank participant:  I theta'' + d_c theta' = - sum_i u_i dq_ref_i/dtheta  (model/crank.h),
/// with the knees' q_i, q_i' from their samples (runtime/participant.h, KneeCoupling).
/// Publishes theta, theta', theta'' and each knee's reference q_ref_i, q_ref_i' at every macro
/// point.

#include "runtime/participant.h"
#include "runtime/window_solver.h"

namespace kneecosim {

class CrankParticipant final : public Participant {
 public:
  explicit CrankParticipant(const Scenario& scenario);
  Role role() const override { return Role::kCrank; }
  std::vector<Sample> Initialize(const WaveformStore& inputs) override;
  std::vector<SampleKey> ConvergedInputs(const WindowSpan& span) const override;
  std::vector<Sample> Integrate(const WindowInputs& inputs) override;

 private:
  /// theta'' at t for the crank state (theta, theta') and the knees given by `knee(side)`.
  template <class KneeAt>
  double Acceleration(double theta, double omega, const KneeAt& knee) const;
  CrankState MakeSample(std::int64_t step, double theta, double omega, double alpha) const;

  Scenario scenario_;
  CouplingPlan plan_;
  KneeCoupling knees_;  ///< the knee inputs of the iteration being integrated, read by the RHS
  WindowSolver solver_;
};

}  // namespace kneecosim
