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

#include "runtime/lockstep.h"

namespace kneecosim {

SteppingStats RunMonolithic(const Scenario& scenario, const RowSink& sink,
                            const ProgressCallback& progress = {});

}  // namespace kneecosim
