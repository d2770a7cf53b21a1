#pragma once
/// @file
/// Assembles the rows of trajectory.csv from participants' samples, in step order, whatever
/// order the samples arrive in.

#include <cstdint>
#include <functional>
#include <map>
#include <string>

#include "runtime/messages.h"
#include "runtime/scenario.h"

namespace kneecosim {

/// One row of trajectory.csv (SPEC section 4 column order).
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

/// Collects samples and emits row k as soon as left, right and crank samples of step k are all in
/// and every earlier row has been emitted. Samples of negative steps (history) are ignored.
class TrajectoryAssembler {
 public:
  TrajectoryAssembler(const Scenario& scenario, RowSink sink);
  void Add(const Sample& sample);
  /// Next step whose row is still incomplete.
  std::int64_t next_step() const { return next_step_; }

 private:
  struct Partial {
    TrajectoryRow row;
    unsigned mask = 0;
  };
  void Flush();

  Scenario scenario_;
  RowSink sink_;
  std::map<std::int64_t, Partial> pending_;
  std::int64_t next_step_ = 0;
};

}  // namespace kneecosim
