#include "model/torque_drive.h"

#include <cmath>
#include <numbers>

namespace kneecosim::model {

double Sech(double u) {
  const double e = std::exp(-std::fabs(u));  // in [0, 1]: never overflows
  return 2.0 * e / (1.0 + e * e);
}

double KinkFactor(double xi, double s) {
  constexpr double kHalfPi = std::numbers::pi / 2.0;
  if (s == 0.0) {
    if (xi > 0.0) return kHalfPi;
    if (xi < 0.0) return 0.0;
    return kHalfPi / 2.0;  // the 0/0 point
  }
  const double z = xi / s;
  return z > 0.0 ? kHalfPi - std::atan(std::exp(-z)) : std::atan(std::exp(z));
}

namespace {
double VelocityFactor(double v) { return std::sqrt(std::fmax(0.0, (1.0 - v) * (1.0 + v))); }
}  // namespace

double SineGordonKink(const TorqueDriveParams& params, double x, double t) {
  const double v = std::sin(params.excitation_frequency_rad_s * t);
  return 4.0 * KinkFactor(x - t * v, VelocityFactor(v));
}

double KdvSoliton(const TorqueDriveParams& params, double x, double t) {
  return Sech(x - t + params.tau_s);
}

TorqueSample EvaluateTorqueDrive(const TorqueDriveParams& params, double t) {
  const double x = params.muscle_length_change_cm;
  const double w = params.excitation_frequency_rad_s;
  const double v = std::sin(w * t);
  const double v_rate = w * std::cos(w * t);
  // sqrt(1 - v^2) written as a product keeps |v| = 1 exactly at s = 0.
  const double s = VelocityFactor(v);
  const double xi = x - t * v;

  const double kink = KinkFactor(xi, s);
  const double u = x - t + params.tau_s;
  const double soliton = Sech(u);

  // d/dt atan(exp(z)) = sech(z) / 2 * dz/dt, z = xi / s.
  double kink_rate = 0.0;
  if (s > 0.0) {
    const double sech_z = Sech(xi / s);
    if (sech_z > 0.0) {
      // dz/dt = (-v - t v') / s + xi v v' / s^3; s >= ~1e-8 here, so s^3 does not underflow.
      const double dz_dt = (-v - t * v_rate) / s + xi * v * v_rate / (s * s * s);
      kink_rate = 0.5 * sech_z * dz_dt;
    }
  }
  // d/dt sech(x - t + tau) = sech(u) tanh(u).
  const double soliton_rate = soliton * std::tanh(u);

  return TorqueSample{kink * soliton, kink_rate * soliton + kink * soliton_rate};
}

}  // namespace kneecosim::model
