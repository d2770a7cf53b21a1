#pragma once
/// @file
/// Kink-soliton muscle torque drive of Gojkovic & Ivancevic, "Control of the Extension-Flexion
/// Cycle of Human Knees During Bicycle Riding ..." (paper Eq. `torque`):
///
///     v(t)    = sin(w t)                                    excitation velocity, w in rad/s
///     T(t, x) = atan(exp((x - t v) / sqrt(1 - v^2))) * sech(x - t + tau)
///
/// x is the muscle length change (cm), tau the excitation-contraction delay (s).
///
/// Departures from the paper (docs/model.md#the-model):
/// - Where |v| = 1 the exponent is +-inf: the limits atan(exp(+inf)) = pi/2 and
///   atan(exp(-inf)) = 0 are used, and pi/4 at the 0/0 point (x - t v = 0, |v| = 1).
/// - The kink factor is evaluated without overflow: for z > 0, atan(exp(z)) = pi/2 - atan(exp(-z)).
/// - dT/dt is analytic; where |v| = 1 its kink part is taken as its limit 0.
/// Domain: every finite t and x; the result is always finite (never NaN).

namespace kneecosim::model {

/// Parameters of the torque drive (paper values: tau = 0.1 s, w = 5 rad/s).
struct TorqueDriveParams {
  double muscle_length_change_cm = 2.0;     ///< x
  double tau_s = 0.1;                       ///< excitation-contraction delay
  double excitation_frequency_rad_s = 5.0;  ///< w
};

/// T(t, x) and its time derivative.
struct TorqueSample {
  double torque = 0.0;       ///< T, dimensionless (normalised to amplitude ~ pi/2)
  double torque_rate = 0.0;  ///< dT/dt in 1/s
};

/// sech(u) = 1 / cosh(u), evaluated without overflow for any finite or infinite u.
double Sech(double u);

/// atan(exp(xi / s)) for s >= 0, with the limits of the file comment where s = 0.
double KinkFactor(double xi, double s);

/// Sine-Gordon kink u = 4 atan(exp((x - t v) / sqrt(1 - v^2))), v = sin(w t) (paper Eq. `kink`,
/// positive sign; the antikink is its negative). Same limits as the torque drive.
double SineGordonKink(const TorqueDriveParams& params, double x, double t_s);

/// KdV soliton u = sech(x - t + tau) (paper Eq. `sech`, positive sign).
double KdvSoliton(const TorqueDriveParams& params, double x, double t_s);

/// T(t, x) and dT/dt at time t (any sign: negative t is the delay equation's history).
TorqueSample EvaluateTorqueDrive(const TorqueDriveParams& params, double t_s);

}  // namespace kneecosim::model
