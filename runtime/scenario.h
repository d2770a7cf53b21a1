#pragma once
/// @file
/// A fully resolved scenario: every parameter of one run, after defaults, file and --set
/// overrides. Plain values only; loading and validation live in scenario_loader.h.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "model/crank.h"
#include "model/cvode_integrator.h"
#include "model/knee.h"
#include "model/torque_drive.h"

namespace kneecosim {

/// Initial state. A knee value flagged `from_pedals` is where the pedal puts it:
/// q(0) = q_ref(theta(0)), q'(0) = dq_ref/dtheta * theta'(0).
struct InitialState {
  double left_q_rad = 0.0;
  double left_qdot_rad_s = 0.0;
  double right_q_rad = 0.0;
  double right_qdot_rad_s = 0.0;
  double crank_theta_rad = 1.5707963267948966;  // pi/2: theta = 0 is a dead centre
  double crank_omega_rad_s = 0.0;
  bool left_from_pedals = false;
  bool left_qdot_from_pedals = false;
  bool right_from_pedals = false;
  bool right_qdot_from_pedals = false;
};

/// How participants exchange their outputs (docs/model.md#co-simulation-semantics, docs/waveform.md).
enum class CosimScheme {
  kWaveform,  ///< windows of W macro steps, iterated to convergence (the default)
  kJacobi,    ///< one exchange per macro step, inputs held or extrapolated: W = 1, one iteration
};
/// "waveform" / "jacobi".
const char* CosimSchemeName(CosimScheme scheme);

/// The largest window (macro steps): the bound of the wire's waveform sequences.
inline constexpr std::int64_t kMaxWindowSteps = 1000;

/// Co-simulation settings (docs/model.md#co-simulation-semantics, docs/waveform.md).
struct CosimSettings {
  double t_end_s = 10.0;
  double step_s = 1e-3;  ///< macro step h
  model::IntegratorTolerances tolerances;
  int extrapolation_order = 0;  ///< Jacobi: 0 inputs held over the step; 1 linear extrapolation
  CosimScheme scheme = CosimScheme::kWaveform;
  std::int64_t window_steps = 0;  ///< waveform: macro steps per window; 0: tau / h
  double tolerance = 1e-10;       ///< waveform: largest residual accepted (signals' own units)
  int max_iterations = 30;        ///< waveform: iterations before a window fails
  /// Macro steps between restart points (checkpoints, docs/faults.md); 0: one window's worth
  /// (the window for waveform, tau / h for Jacobi). A multiple of the window.
  std::int64_t checkpoint_every = 0;
};

/// A parameter sweep: one run per value of `key` (e.g. "model.J").
struct Sweep {
  std::string key;
  std::vector<double> values;
  std::string figure;  ///< which paper figure it reproduces ("fig6", "fig7", "fig8")
};

/// Everything one run needs.
struct Scenario {
  std::string name;
  model::TorqueDriveParams drive;
  model::KneeParams knee;
  double left_drive_gain = 1.0;   ///< c
  double right_drive_gain = 0.5;  ///< c_R
  model::CrankParams crank;
  InitialState initial;
  CosimSettings cosim;
  std::optional<Sweep> sweep;

  /// Number of macro steps: round(t_end / h).
  std::int64_t StepCount() const;
  /// tau / h, a whole number >= 1 after validation.
  std::int64_t DelaySteps() const;
  /// Macro steps per window: 1 for Jacobi; cosim.window, or tau / h when it is 0, for waveform.
  std::int64_t WindowSteps() const;
  /// Macro steps between checkpoints: cosim.checkpoint_every, or (0) the window for waveform
  /// and tau / h for Jacobi.
  std::int64_t CheckpointSteps() const;
  /// Iterations a window may take: 1 for Jacobi.
  int MaxIterations() const;
  /// Number of windows: ceil(StepCount() / WindowSteps()).
  std::int64_t WindowCount() const;
  /// Time of grid point k: k h (computed, never accumulated, so every process agrees bit for bit).
  double TimeAt(std::int64_t step) const { return static_cast<double>(step) * cosim.step_s; }
};

/// Initial knee angle and rate of one side, resolving "from the pedals".
struct KneeInitial {
  double q_rad;
  double qdot_rad_s;
};
KneeInitial ResolveKneeInitial(const Scenario& scenario, model::Side side);

}  // namespace kneecosim
