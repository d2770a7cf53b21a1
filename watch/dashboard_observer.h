#pragma once
/// @file
/// The data source of `kneecosim dashboard` (docs/dashboard.md): the passive observer of
/// dds/observer.h ("kneecosim-observer", like `kneecosim topics | echo | hz | record`) following
/// every run on a domain, handed out as plain C++ snapshots. It never writes on any topic and
/// reads the per-step data BEST_EFFORT, so no writer ever waits for it.
///
/// This header is the seam between the wire and the web: which topics and fields the numbers
/// come from is in dashboard_observer.cpp, and the HTTP side sees only the structs below.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dds/dds_options.h"

namespace kneecosim::dashboard {

/// One co-simulation participant of a run, as far as the observer has seen it.
struct ParticipantInfo {
  std::string role;      ///< "left_leg", "right_leg", "crank"
  std::string host;      ///< "" if its handshake was not seen (the observer came late)
  std::int64_t pid = 0;  ///< 0 if unknown
  std::vector<std::string> addresses;  ///< IPv4 unicast locators it announced in discovery
  /// "joined" (accepted by the orchestrator), "ready", "stepping", "done", "lost" (its process
  /// left before its done), "stopped" (it left after the run was aborted).
  std::string phase;
  std::int64_t last_step = -1;  ///< last step of its that the observer received
};

/// The pedal map and leg geometry of a run (its scenario's [crank] table), for drawing.
struct LegGeometry {
  std::string kinematics = "cosine";  ///< "cosine" or "planar"
  double crank_radius_m = 0.17;
  double thigh_length_m = 0.46;
  double shank_length_m = 0.46;
  double hip_x_m = -0.15;  ///< crank centre at the origin, x forward, y up
  double hip_y_m = 0.70;
  double q0_rad = 0.5;         ///< cosine map q0 + A cos(theta)
  double amplitude_rad = 0.5;  ///< A
};

/// Everything known about one run at one moment.
struct RunSnapshot {
  std::string run_id;
  std::string scenario_name;  ///< "" until the configuration was seen
  /// "configured" (configuration seen, nobody stepping yet), "joining", "stepping", "done",
  /// "aborted", "lost" (a participant or the orchestrator left before the end).
  std::string status;
  std::string reason;                         ///< why aborted or lost; "" otherwise
  std::vector<ParticipantInfo> participants;  ///< left leg, right leg, crank (those seen)
  std::int64_t step = -1;       ///< last complete trajectory row (every role's state in)
  std::int64_t step_count = 0;  ///< steps of the whole run (0 if unknown)
  double step_s = 0;            ///< macro step h
  double t_s = 0;               ///< simulated time of `step`
  double t_end_s = 0;
  /// Complete rows per wall second (last ~2 s; the whole time seen once done); unset when not
  /// measured: fewer than two batches of rows seen, or (once over) less than a tenth of the run
  /// (a dashboard started near its end must not report 0 steps/s).
  std::optional<double> steps_per_s;
  std::optional<double> real_time_factor;  ///< simulated seconds per wall second
  /// Waveform iterations per window; empty while the wire does not carry it (shown "n/a").
  std::optional<double> iterations_per_window;
  LegGeometry geometry;
  std::string scenario_json;  ///< the canonical scenario JSON of the run's configuration
  double first_seen_s = 0;    ///< observer's clock (s since it started): runs sort by it
};

/// One complete row of a run's trajectory: the same numbers as its trajectory.csv row.
struct TrajectoryPoint {
  std::int64_t step = 0;
  double t_s = 0;
  double left_q_rad = 0, left_qdot_rad_s = 0;
  double right_q_rad = 0, right_qdot_rad_s = 0;
  double crank_theta_rad = 0, crank_omega_rad_s = 0;
};

/// Joins `dds.domain_id` as a passive observer (`dds.run_id` not empty: that run only) and
/// follows the runs on it until destroyed. Thread-safe.
class DashboardObserver {
 public:
  /// Throws ProtocolError if the DDS participant or a reader cannot be created.
  explicit DashboardObserver(const DdsOptions& dds);
  ~DashboardObserver();
  DashboardObserver(const DashboardObserver&) = delete;
  DashboardObserver& operator=(const DashboardObserver&) = delete;

  /// Every run seen, oldest first.
  std::vector<RunSnapshot> Runs() const;
  /// Up to `max_points` complete rows of `run_id` with step > `after_step`, in step order
  /// (the oldest first). Each run keeps its last kMaxPointsPerRun rows.
  std::vector<TrajectoryPoint> Points(const std::string& run_id, std::int64_t after_step,
                                      std::size_t max_points) const;
  /// Blocks until anything changed since `version` (a value this returned before; 0 at first)
  /// or `timeout` passed, or Close() was called; returns the current version.
  std::uint64_t WaitForChange(std::uint64_t version, std::chrono::milliseconds timeout) const;
  /// Shutdown: every WaitForChange returns at once from now on (the data stays readable).
  void Close();

  static constexpr std::size_t kMaxPointsPerRun = 500000;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kneecosim::dashboard
