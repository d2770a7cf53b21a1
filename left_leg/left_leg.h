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

/// The drive T(t), dT/dt(t) at the times of one window's runs, in the order they are asked for.
/// A window's later iterations replay the steps of its first one, so they evaluate the
/// right-hand side (and the samples) at exactly the same times, and the drive, a function of t
/// alone, is looked up instead of evaluated again: a quarter of the left leg's work. Exact: a
/// time that differs from the one recorded at that place is evaluated.
class DriveMemo {
 public:
  /// A window's run begins: its first iteration records (what it held is forgotten), a later
  /// one reads from the start.
  void Begin(bool record);
  model::TorqueSample At(const model::TorqueDriveParams& params, double t_s);

 private:
  std::vector<std::pair<double, model::TorqueSample>> entries_;
  std::size_t next_ = 0;
  bool record_ = true;
};

class LeftLegParticipant final : public Participant {
 public:
  explicit LeftLegParticipant(const Scenario& scenario);
  Role role() const override { return Role::kLeftLeg; }
  std::vector<Sample> Initialize(const WaveformStore& inputs) override;
  std::vector<SampleKey> ConvergedInputs(const WindowSpan& span) const override;
  std::vector<Sample> Integrate(const WindowInputs& inputs) override;

 private:
  double Acceleration(double t, double q, double qdot);
  LegState MakeSample(std::int64_t step, double q, double qdot, double qddot);

  Scenario scenario_;
  CouplingPlan plan_;
  PedalCoupling pedal_;  ///< the crank input of the iteration being integrated, read by the RHS
  DriveMemo drive_;      ///< T(t) of the window being iterated
  WindowSolver solver_;
};

}  // namespace kneecosim
