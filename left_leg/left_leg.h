#pragma once
/// @file
/// Left leg (quadriceps extension):  J q_L'' + a q_L' + b q_L^3 = c T(t, x) + u_L
/// u_L = k (q_ref_L - q_L) + d (q_ref_L' - q_L'), q_ref_L from the crank (runtime/participant.h,
/// PedalCoupling). Publishes T(t_k) and dT/dt(t_k) with its state at every macro point, and the
/// history T(t_j), j = -tau/h .. 0, in its initial waveform, which the right leg's delayed drive
/// reads.

#include "runtime/participant.h"
#include "runtime/window_solver.h"

namespace kneecosim {

class LeftLegParticipant final : public Participant {
 public:
  explicit LeftLegParticipant(const Scenario& scenario);
  Role role() const override { return Role::kLeftLeg; }
  std::vector<Sample> Initialize(const WaveformStore& inputs) override;
  std::vector<SampleKey> ConvergedInputs(const WindowSpan& span) const override;
  std::vector<Sample> Integrate(const WindowInputs& inputs) override;

 private:
  double Acceleration(double t, double q, double qdot) const;
  LegState MakeSample(std::int64_t step, double q, double qdot, double qddot) const;

  Scenario scenario_;
  CouplingPlan plan_;
  PedalCoupling pedal_;  ///< the crank input of the iteration being integrated, read by the RHS
  WindowSolver solver_;
};

}  // namespace kneecosim
