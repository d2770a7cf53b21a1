#include "runtime/trajectory.h"

#include <fmt/format.h>

namespace kneecosim {

std::string FormatRow(const TrajectoryRow& r) {
  return fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n",
                     r.t_s, r.left_q, r.left_qdot, r.left_torque, r.right_q, r.right_qdot,
                     r.right_torque, r.crank_theta, r.crank_omega);
}

TrajectoryAssembler::TrajectoryAssembler(const Scenario& scenario, RowSink sink)
    : scenario_(scenario), sink_(std::move(sink)) {}

void TrajectoryAssembler::Add(const Sample& sample) {
  const std::int64_t step = StepOf(sample);
  if (step < next_step_) return;  // history, or a duplicate of an emitted row
  Partial& partial = pending_[step];
  partial.row.t_s = scenario_.TimeAt(step);
  if (const auto* leg = std::get_if<LegState>(&sample)) {
    if (leg->role == Role::kLeftLeg) {
      partial.row.left_q = leg->q_rad;
      partial.row.left_qdot = leg->qdot_rad_s;
      partial.row.left_torque = leg->drive_torque;
    } else {
      partial.row.right_q = leg->q_rad;
      partial.row.right_qdot = leg->qdot_rad_s;
      partial.row.right_torque = leg->drive_torque;
    }
  } else {
    const auto& crank = std::get<CrankState>(sample);
    partial.row.crank_theta = crank.theta_rad;
    partial.row.crank_omega = crank.omega_rad_s;
  }
  partial.mask |= 1u << static_cast<unsigned>(RoleOf(sample));
  Flush();
}

void TrajectoryAssembler::Flush() {
  for (auto it = pending_.begin();
       it != pending_.end() && it->first == next_step_ && it->second.mask == 7u;
       it = pending_.erase(it)) {
    sink_(next_step_, it->second.row);
    ++next_step_;
  }
}

}  // namespace kneecosim
