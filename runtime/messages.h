#pragma once
/// @file
/// The samples participants exchange, independent of any transport. A sample stamped `step` k
/// holds a participant's outputs at t_k = k h; inputs are matched by (role, step), never by
/// arrival order, which is what makes every run bitwise deterministic.

#include <array>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace kneecosim {

/// The three participants of a run.
enum class Role : std::uint8_t { kLeftLeg = 0, kRightLeg = 1, kCrank = 2 };
inline constexpr std::array<Role, 3> kAllRoles = {Role::kLeftLeg, Role::kRightLeg, Role::kCrank};

/// "left_leg", "right_leg", "crank".
std::string RoleName(Role role);

/// State of one knee at t_k. The left leg also publishes its history for steps -tau/h .. -1.
struct LegState {
  Role role = Role::kLeftLeg;
  std::int64_t step = 0;
  double q_rad = 0.0;
  double qdot_rad_s = 0.0;
  double qddot_rad_s2 = 0.0;  ///< q'' at t_k: with q' it makes q' a Hermite waveform (docs/waveform.md)
  double drive_torque = 0.0;  ///< c T(t, x) (left) or c_R T(t - tau, x) (right): the muscle drive
  double kink_torque = 0.0;   ///< T(t, x) (left) or T(t - tau, x) (right)
  double kink_torque_rate = 0.0;  ///< dT/dt of kink_torque, 1/s
};

/// State of the crank at t_k and the reference it asks of each knee (index: model::Side).
struct CrankState {
  std::int64_t step = 0;
  double theta_rad = 0.0;
  double omega_rad_s = 0.0;
  double alpha_rad_s2 = 0.0;  ///< theta'' at t_k
  std::array<double, 2> q_ref_rad = {0.0, 0.0};
  std::array<double, 2> q_ref_rate_rad_s = {0.0, 0.0};
};

using Sample = std::variant<LegState, CrankState>;

inline Role RoleOf(const Sample& sample) {
  return std::holds_alternative<CrankState>(sample) ? Role::kCrank
                                                    : std::get<LegState>(sample).role;
}
inline std::int64_t StepOf(const Sample& sample) {
  return std::visit([](const auto& s) { return s.step; }, sample);
}

/// One participant's outputs over one window in one iteration (docs/waveform.md): its samples at the
/// window's macro points after the window start, steps first + 1 .. last. Window -1 is the
/// initial waveform: the state at t_0 (and the left leg's history t_j < 0).
struct Waveform {
  Role role = Role::kLeftLeg;
  std::int64_t window = 0;
  int iteration = 0;
  /// Largest |change| of a sample this participant's consumers iterate on, against its
  /// waveform of the previous iteration (the guess for iteration 1); 0 when no consumer iterates
  /// on its outputs.
  double residual = 0.0;
  std::vector<Sample> points;
};

}  // namespace kneecosim
