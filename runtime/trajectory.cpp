#include "runtime/trajectory.h"

#include <fmt/format.h>

namespace kneecosim {

std::string FormatRow(const TrajectoryRow& r) {
  return fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n",
                     r.t_s, r.left_q, r.left_qdot, r.left_torque, r.right_q, r.right_qdot,
                     r.right_torque, r.crank_theta, r.crank_omega);
}

}  // namespace kneecosim
