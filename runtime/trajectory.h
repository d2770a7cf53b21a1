#pragma once
/// @file
/// The rows of trajectory.csv (the recorder that assembles them from converged waveforms is in
/// runtime/window_driver.h).

#include <cstdint>
#include <functional>
#include <string>

#include "runtime/messages.h"
#include "runtime/scenario.h"

namespace kneecosim {

/// One row of trajectory.csv (the column order of docs/running.md#outputs).
struct TrajectoryRow {
  double t_s = 0.0;
  double left_q = 0.0, left_qdot = 0.0, left_torque = 0.0;
  double right_q = 0.0, right_qdot = 0.0, right_torque = 0.0;
  double crank_theta = 0.0, crank_omega = 0.0;
};

inline constexpr const char* kTrajectoryHeader =
    "t,left_q,left_qdot,left_torque,right_q,right_qdot,right_torque,crank_theta,crank_omega";

/// "%.17g" of every column, comma separated, newline terminated: round-trip exact.
std::string FormatRow(const TrajectoryRow& row);

/// Receives complete rows in step order.
using RowSink = std::function<void(std::int64_t step, const TrajectoryRow& row)>;

}  // namespace kneecosim
