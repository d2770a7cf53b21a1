#include "model/crank.h"

#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <string>

#include "model/errors.h"

namespace kneecosim::model {
namespace {

PedalReference CosineReference(const CrankParams& crank, double phase) {
  return {crank.q0_rad + crank.amplitude_rad * std::cos(phase),
          -crank.amplitude_rad * std::sin(phase)};
}

PedalReference PlanarReference(const PlanarLegGeometry& leg, double phase) {
  const Eigen::Vector2d hip(leg.hip_x_m, leg.hip_y_m);
  const Eigen::Vector2d pedal =
      leg.crank_radius_m * Eigen::Vector2d(std::cos(phase), std::sin(phase));
  const Eigen::Vector2d pedal_rate =
      leg.crank_radius_m * Eigen::Vector2d(-std::sin(phase), std::cos(phase));
  const Eigen::Vector2d hip_to_pedal = pedal - hip;
  const double d2 = hip_to_pedal.squaredNorm();
  const double l1 = leg.thigh_length_m;
  const double l2 = leg.shank_length_m;
  // Law of cosines: d^2 = l1^2 + l2^2 - 2 l1 l2 cos(gamma), gamma the interior knee angle.
  const double cos_gamma = (l1 * l1 + l2 * l2 - d2) / (2.0 * l1 * l2);
  if (!(cos_gamma > -1.0 && cos_gamma < 1.0)) {
    throw NumericalError("planar kinematics: the leg (thigh " + std::to_string(l1) + " m, shank " +
                         std::to_string(l2) + " m) cannot reach the pedal at distance " +
                         std::to_string(std::sqrt(d2)) +
                         " m from the hip; valid: " + std::to_string(std::fabs(l1 - l2)) +
                         " < distance < " + std::to_string(l1 + l2));
  }
  const double gamma = std::acos(cos_gamma);
  const double d2_rate = 2.0 * hip_to_pedal.dot(pedal_rate);
  // cos(gamma)' = -d2' / (2 l1 l2) = -sin(gamma) gamma'; q = pi - gamma.
  const double gamma_rate = d2_rate / (2.0 * l1 * l2 * std::sin(gamma));
  return {std::numbers::pi - gamma, -gamma_rate};
}

}  // namespace

PedalReference EvaluatePedalReference(const CrankParams& crank, Side side, double theta_rad) {
  const double phase = side == Side::kLeft ? theta_rad : theta_rad + std::numbers::pi;
  return crank.kinematics == Kinematics::kCosine ? CosineReference(crank, phase)
                                                 : PlanarReference(crank.planar, phase);
}

std::string KinematicsName(Kinematics kinematics) {
  return kinematics == Kinematics::kCosine ? "cosine" : "planar";
}

}  // namespace kneecosim::model
