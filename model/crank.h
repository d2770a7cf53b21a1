#pragma once
/// @file
/// Bicycle crank with compliant cleats (docs/model.md#the-model; ours, it closes the loop the paper leaves
/// open). The pedal at crank angle theta asks knee i for a reference angle q_ref_i(theta):
///
///     cosine map: q_ref_L = q0 + A cos(theta),   q_ref_R = q0 + A cos(theta + pi)
///     planar map: a two-link leg (hip, thigh, shank) whose foot is on a pedal of a crank of
///                 radius r; the knee flexion angle pi - gamma comes from the law of cosines.
///
///     u_i = k (q_ref_i - q_i) + d (q_ref_i' - q_i')                 torque on knee i
///     I theta'' + d_c theta' = - sum_i u_i dq_ref_i/dtheta          reaction on the crank
///
/// With a = d = d_c = 0 and no drive the crank-knee system conserves
///     E = sum_i (J q_i'^2 / 2 + b q_i^4 / 4 + k (q_ref_i - q_i)^2 / 2) + I theta'^2 / 2.

#include <string>

namespace kneecosim::model {

enum class Side { kLeft = 0, kRight = 1 };

enum class Kinematics { kCosine, kPlanar };

/// Geometry of the planar two-link leg, in metres, crank centre at the origin, x forward, y up.
struct PlanarLegGeometry {
  double crank_radius_m = 0.17;
  double thigh_length_m = 0.46;
  double shank_length_m = 0.46;
  double hip_x_m = -0.15;
  double hip_y_m = 0.70;
};

/// Crank, cleat and pedal-map parameters (defaults: docs/running.md#scenario-keys).
struct CrankParams {
  double inertia = 1.0;          ///< I
  double damping = 0.1;          ///< d_c, ergometer damping
  double cleat_stiffness = 0.0;  ///< k
  double cleat_damping = 0.0;    ///< d
  double q0_rad = 0.5;           ///< cosine map offset
  double amplitude_rad = 0.5;    ///< cosine map amplitude A
  Kinematics kinematics = Kinematics::kCosine;
  PlanarLegGeometry planar;
};

/// q_ref(theta) and dq_ref/dtheta for one knee.
struct PedalReference {
  double q_ref_rad = 0.0;
  double dq_ref_dtheta = 0.0;
};

/// The pedal map for knee `side` at crank angle theta. Throws NumericalError if the planar leg
/// cannot reach the pedal.
PedalReference EvaluatePedalReference(const CrankParams& crank, Side side, double theta_rad);

/// u = k (q_ref - q) + d (q_ref' - q'), the cleat torque on the knee.
inline double CleatTorque(const CrankParams& crank, double q_ref, double q_ref_rate, double q,
                          double qdot) {
  return crank.cleat_stiffness * (q_ref - q) + crank.cleat_damping * (q_ref_rate - qdot);
}

/// theta'' for the given crank speed and reaction torque -sum_i u_i dq_ref_i/dtheta.
inline double CrankAcceleration(const CrankParams& crank, double omega_rad_s,
                                double reaction_torque) {
  return (reaction_torque - crank.damping * omega_rad_s) / crank.inertia;
}

/// "cosine" / "planar".
std::string KinematicsName(Kinematics kinematics);

}  // namespace kneecosim::model
