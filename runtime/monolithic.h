#pragma once
/// @file
/// Monolithic reference: the whole coupled system in one CVODE solve, the reference that
/// co-simulation error and convergence order are measured against. State
///     y = [q_L, q_L', q_R, q_R', theta, theta']
///     J q_L'' + a q_L' + b q_L^3 = c   T(t, x)       + u_L
///     J q_R'' + a q_R' + b q_R^3 = c_R T(t - tau, x) + u_R
///     I theta'' + d_c theta'     = - sum_i u_i dq_ref_i/dtheta
/// with u_i = k (q_ref_i(theta) - q_i) + d (dq_ref_i/dtheta theta' - q_i') evaluated exactly and
/// T(t - tau) analytic (its history for t < tau is T at negative times). Rows are CVODE's dense
/// output at t_k.

#include "model/cvode_integrator.h"
#include "runtime/lockstep.h"

namespace kneecosim {

SteppingStats RunMonolithic(const Scenario& scenario, const RowSink& sink,
                            const ProgressCallback& progress = {});

/// The tolerances of RunReference, whatever the scenario's cosim.rtol / cosim.atol.
inline constexpr model::IntegratorTolerances kReferenceTolerances{1e-13, 1e-15};

/// The tight reference (`--mode reference`): the same coupled system with an 8th-order explicit
/// Runge-Kutta pair (ARKODE ERKStep, Fehlberg 13-7-8) at kReferenceTolerances, one run per
/// macro interval so that every row is the end of a step, never an interpolation. Slower than
/// RunMonolithic; what the co-simulation's and the monolithic run's errors are measured
/// against (docs/waveform.md).
SteppingStats RunReference(const Scenario& scenario, const RowSink& sink,
                           const ProgressCallback& progress = {});

}  // namespace kneecosim
