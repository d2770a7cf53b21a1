#pragma once
/// @file
/// Hill-type knee of the paper (Eq. `Hill`), an inertia - linear damper - cubic spring joint:
///
///     J q'' + a q' + b q^3 = drive + u
///
/// with a the linear damper and b the cubic spring (the paper's prose swaps the two words; its
/// equation is what counts). drive is c T(t, x) for the left quadriceps and c_R T(t - tau, x) for
/// the right hamstrings; u is the pedal interaction torque from the crank (crank.h).

namespace kneecosim::model {

/// Knee parameters (paper: J = a = b = 1).
struct KneeParams {
  double inertia = 1.0;          ///< J
  double damping = 1.0;          ///< a, linear damper
  double cubic_stiffness = 1.0;  ///< b, cubic spring
};

/// q'' of the knee for the given state and torques. Pure function.
inline double KneeAcceleration(const KneeParams& knee, double q_rad, double qdot_rad_s,
                               double drive_torque, double interaction_torque) {
  return (drive_torque + interaction_torque - knee.damping * qdot_rad_s -
          knee.cubic_stiffness * q_rad * q_rad * q_rad) /
         knee.inertia;
}

}  // namespace kneecosim::model
