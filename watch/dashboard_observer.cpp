// The dashboard's data source (watch/dashboard_observer.h): the one file that knows which topics
// and fields the dashboard's numbers come from, read through the passive observer
// (dds/observer.h; the topics: dds/topics.h, docs/protocol.md):
//   the configuration                RELIABLE, TRANSIENT_LOCAL: scenario name, step, geometry
//   the announce ack, ready          RELIABLE, VOLATILE: who joined (host, pid), who is ready
//   done, abort                      RELIABLE (done TRANSIENT_LOCAL): the end of a run
//   each role's state                BEST_EFFORT, VOLATILE: every role's waveforms (one sample
//                                    per window and iteration, docs/waveform.md)
// A role's last iteration of a window is its converged one (it publishes no other after it), so
// a row is taken once every role has moved on to a later window (or said done). A lost
// BEST_EFFORT sample leaves a gap in the plots, or an earlier iteration's values, nothing more.

#include "watch/dashboard_observer.h"

#include <fmt/format.h>

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>

#include "dds/observer.h"
#include "model/errors.h"
#include "runtime/messages.h"

namespace kneecosim::dashboard {

using Clock = std::chrono::steady_clock;
using observe::Decoded;
using observe::Row;

namespace {

/// Steps/s is measured over the complete rows that arrived in this last stretch of wall time.
constexpr std::chrono::milliseconds kRateWindow{2000};
/// Half-filled rows further than this behind the newest complete row are dropped (their batch
/// of another role was lost: BEST_EFFORT).
constexpr std::int64_t kPendingHorizonSteps = 4096;

/// The role slot of a role's name (its Role: 0 left leg, 1 right leg, 2 crank); -1 if unknown.
int RoleIndex(const std::string& role) {
  for (const Role r : kAllRoles) {
    if (RoleName(r) == role) return static_cast<int>(r);
  }
  return -1;
}

/// A trajectory row being filled by the three roles' waveforms: per role, the (window,
/// iteration) its values come from (iteration -1: none yet).
struct PendingRow {
  TrajectoryPoint point;
  std::array<std::int64_t, 3> window{-2, -2, -2};
  std::array<int, 3> iteration{-1, -1, -1};
};

/// One participant of one run.
struct ParticipantState {
  bool seen = false;
  std::string host;
  std::int64_t pid = 0;
  bool joined = false, ready = false, stepping = false, done = false, left = false;
  bool left_before_end = false;  ///< left before its done and before any abort: lost
  std::int64_t last_step = -1;
  std::optional<std::string> process;  ///< its DDS participant, from any sample it wrote
};

/// Everything the observer keeps of one run.
struct RunState {
  std::string run_id;
  Clock::time_point first_seen;
  bool configured = false;
  std::string scenario_name, scenario_json;
  std::int64_t step_count = 0;
  double step_s = 0, t_end_s = 0;
  LegGeometry geometry;
  std::optional<std::string> orchestrator;  ///< the config's writer
  bool orchestrator_left = false;
  std::array<ParticipantState, 3> participants;
  std::map<std::int64_t, PendingRow> pending;             ///< by step
  std::array<std::int64_t, 3> newest_window{-2, -2, -2};  ///< per role
  std::map<std::int64_t, int> window_iterations;          ///< most iterations seen per window
  std::int64_t windows_counted = 0, iterations_counted = 0;
  std::deque<TrajectoryPoint> points;  ///< complete rows, in step order
  std::optional<std::string> abort_reason;
  /// (arrival, step) of complete rows, for steps/s.
  std::deque<std::pair<Clock::time_point, std::int64_t>> arrivals;
  std::optional<std::pair<Clock::time_point, std::int64_t>> first_arrival, last_arrival;
};

/// The start time (microseconds since the epoch) in a run id made by MakeRunId
/// (<host>-<pid>-<hex>), or nullopt for any other id. Only a plausible time counts (2001-2100).
std::optional<std::int64_t> StartFromRunId(const std::string& run_id) {
  const auto dash = run_id.rfind('-');
  if (dash == std::string::npos || dash + 1 >= run_id.size()) return std::nullopt;
  const std::string hex = run_id.substr(dash + 1);
  if (hex.size() < 11 || hex.size() > 14 ||
      hex.find_first_not_of("0123456789abcdef") != std::string::npos) {
    return std::nullopt;
  }
  const std::int64_t micros = std::stoll(hex, nullptr, 16);
  constexpr std::int64_t k2001 = 978'307'200'000'000, k2100 = 4'102'444'800'000'000;
  if (micros < k2001 || micros > k2100) return std::nullopt;
  return micros;
}

/// Reads the scenario's name, step, end time and leg geometry from its canonical JSON
/// (config/scenario_loader.h, ScenarioToJson); what is missing keeps its default.
void ReadScenario(const std::string& json_text, RunState& run) {
  const nlohmann::json json = nlohmann::json::parse(json_text, nullptr, false);
  if (json.is_discarded() || !json.is_object()) return;
  const auto number = [&](const char* table, const char* key, double& out) {
    if (json.contains(table) && json[table].contains(key) && json[table][key].is_number()) {
      out = json[table][key].get<double>();
    }
  };
  if (json.contains("scenario") && json["scenario"].contains("name") &&
      json["scenario"]["name"].is_string()) {
    run.scenario_name = json["scenario"]["name"].get<std::string>();
  }
  number("cosim", "step", run.step_s);
  number("cosim", "t_end", run.t_end_s);
  LegGeometry& g = run.geometry;
  if (json.contains("crank") && json["crank"].contains("kinematics") &&
      json["crank"]["kinematics"].is_string()) {
    g.kinematics = json["crank"]["kinematics"].get<std::string>();
  }
  number("crank", "radius", g.crank_radius_m);
  number("crank", "thigh", g.thigh_length_m);
  number("crank", "shank", g.shank_length_m);
  number("crank", "hip_x", g.hip_x_m);
  number("crank", "hip_y", g.hip_y_m);
  number("crank", "q0", g.q0_rad);
  number("crank", "amplitude", g.amplitude_rad);
}

}  // namespace

class DashboardObserver::Impl {
 public:
  explicit Impl(const DdsOptions& dds)
      : run_filter_(dds.run_id), start_(Clock::now()), observer_(dds, false) {
    using topics::TopicId;
    const auto on_match = [this](const topics::Topic&, const std::string& writer, int change) {
      if (change < 0) OnWriterLeft(writer);
    };
    const auto read = [&](TopicId id, void (Impl::*handle)(Decoded&&, const std::string&),
                          bool watch_writers) {
      const topics::Topic& topic = topics::TopicOf(id);
      // Reliable for the low-rate handshake topics only: no writer waits for the dashboard.
      observer_.Read(
          topic, !topic.per_step,
          [this, handle](const topics::Topic&, Decoded&& sample, const std::string& writer) {
            (this->*handle)(std::move(sample), writer);
          },
          watch_writers ? observe::MatchHandler(on_match) : observe::MatchHandler());
    };
    read(TopicId::kConfig, &Impl::OnConfig, true);
    read(TopicId::kAnnounceAck, &Impl::OnAnnounceAck, false);
    read(TopicId::kReady, &Impl::OnReady, false);
    read(TopicId::kDone, &Impl::OnDone, false);
    read(TopicId::kAbort, &Impl::OnAbort, false);
    read(TopicId::kLeftLegState, &Impl::OnWaveform, true);
    read(TopicId::kRightLegState, &Impl::OnWaveform, true);
    read(TopicId::kCrankState, &Impl::OnWaveform, true);
  }

  ~Impl() {
    observer_.StopReading();  // no callback runs after this
  }

  std::vector<RunSnapshot> Runs() const {
    std::lock_guard lock(mutex_);
    std::vector<const RunState*> ordered;
    for (const auto& [id, run] : runs_) ordered.push_back(&run);
    // Oldest first, by when each run started: a dashboard started late sees every run at the
    // same moment, so the time a run was first seen says nothing then. A run id of MakeRunId
    // (<host>-<pid>-<start, microseconds since the epoch, hex>) carries its start; any other run
    // counts as started when first seen.
    const auto started = [&](const RunState* run) {
      if (const std::optional<std::int64_t> micros = StartFromRunId(run->run_id)) return *micros;
      const auto seen = std::chrono::system_clock::now() - (Clock::now() - run->first_seen);
      return static_cast<std::int64_t>(
          std::chrono::duration_cast<std::chrono::microseconds>(seen.time_since_epoch()).count());
    };
    std::stable_sort(ordered.begin(), ordered.end(),
                     [&](const RunState* a, const RunState* b) { return started(a) < started(b); });
    std::vector<RunSnapshot> out;
    for (const RunState* run : ordered) out.push_back(Snapshot(*run));
    return out;
  }

  std::vector<TrajectoryPoint> Points(const std::string& run_id, std::int64_t after_step,
                                      std::size_t max_points) const {
    std::lock_guard lock(mutex_);
    const auto it = runs_.find(run_id);
    if (it == runs_.end()) return {};
    const auto& points = it->second.points;
    auto from = std::upper_bound(
        points.begin(), points.end(), after_step,
        [](std::int64_t step, const TrajectoryPoint& point) { return step < point.step; });
    std::vector<TrajectoryPoint> out;
    for (; from != points.end() && out.size() < max_points; ++from) out.push_back(*from);
    return out;
  }

  std::uint64_t WaitForChange(std::uint64_t version, std::chrono::milliseconds timeout) const {
    std::unique_lock lock(mutex_);
    changed_.wait_for(lock, timeout, [&] { return closed_ || version_ != version; });
    return version_;
  }

  void Close() {
    std::lock_guard lock(mutex_);
    closed_ = true;
    changed_.notify_all();
  }

 private:
  /// The run a sample belongs to, created at its first sample; nullptr if filtered out.
  RunState* RunOf(const std::string& run_id) {
    if (run_id.empty() || (!run_filter_.empty() && run_id != run_filter_)) return nullptr;
    auto [it, created] = runs_.try_emplace(run_id);
    if (created) {
      it->second.run_id = run_id;
      it->second.first_seen = Clock::now();
    }
    return &it->second;
  }

  void Changed() {
    ++version_;
    changed_.notify_all();
  }

  ParticipantState* Slot(RunState& run, const std::string& role) {
    const int index = RoleIndex(role);
    return index < 0 ? nullptr : &run.participants[static_cast<std::size_t>(index)];
  }

  void OnConfig(Decoded&& m, const std::string& writer) {
    std::lock_guard lock(mutex_);
    RunState* run = RunOf(m.run_id);
    if (run == nullptr || m.rows.empty()) return;
    const Row& config = m.rows.front();
    run->configured = true;
    run->step_count = static_cast<std::int64_t>(observe::NumberOf(config, "step_count"));
    run->scenario_json = observe::TextOf(config, "scenario_json");
    run->orchestrator = writer;
    ReadScenario(run->scenario_json, *run);
    for (TrajectoryPoint& point : run->points) {  // rows that came before the configuration
      point.t_s = static_cast<double>(point.step) * run->step_s;
    }
    Changed();
  }

  void OnAnnounceAck(Decoded&& m, const std::string&) {
    if (m.rows.empty() || !observe::BooleanOf(m.rows.front(), "accepted")) return;
    std::lock_guard lock(mutex_);
    RunState* run = RunOf(m.run_id);
    if (run == nullptr) return;
    ParticipantState* p = Slot(*run, m.role);
    if (p == nullptr) return;
    p->seen = p->joined = true;
    p->host = observe::TextOf(m.rows.front(), "host");
    p->pid = static_cast<std::int64_t>(observe::NumberOf(m.rows.front(), "pid"));
    Changed();
  }

  void OnReady(Decoded&& m, const std::string& writer) {
    std::lock_guard lock(mutex_);
    RunState* run = RunOf(m.run_id);
    if (run == nullptr || m.rows.empty()) return;
    ParticipantState* p = Slot(*run, m.role);
    if (p == nullptr) return;
    p->seen = p->joined = p->ready = true;
    p->host = observe::TextOf(m.rows.front(), "host");
    p->pid = static_cast<std::int64_t>(observe::NumberOf(m.rows.front(), "pid"));
    p->process = writer;
    Changed();
  }

  void OnDone(Decoded&& m, const std::string& writer) {
    std::lock_guard lock(mutex_);
    RunState* run = RunOf(m.run_id);
    if (run == nullptr) return;
    ParticipantState* p = Slot(*run, m.role);
    if (p == nullptr) return;
    p->seen = p->done = true;
    p->process = writer;
    // Its last window's rows are final now.
    const bool stepping = p->stepping;
    AfterRecord(*run, static_cast<std::size_t>(p - run->participants.data()), p->last_step, writer);
    p->stepping = stepping;
    Changed();
  }

  void OnAbort(Decoded&& m, const std::string&) {
    std::lock_guard lock(mutex_);
    RunState* run = RunOf(m.run_id);
    if (run == nullptr || run->abort_reason || m.rows.empty()) return;
    run->abort_reason = fmt::format("{}: {}", m.role, observe::TextOf(m.rows.front(), "reason"));
    Changed();
  }

  /// A writer of DDS participant `writer` was unmatched: if it is a process of a run that had
  /// not finished, that process left (exited, killed, or silent for its lease).
  void OnWriterLeft(const std::string& writer) {
    std::lock_guard lock(mutex_);
    bool any = false;
    for (auto& [id, run] : runs_) {
      for (ParticipantState& p : run.participants) {
        if (p.process == writer && !p.left) {
          p.left = any = true;
          p.left_before_end = !p.done && !run.abort_reason;
        }
      }
      if (run.orchestrator == writer && !run.orchestrator_left) {
        run.orchestrator_left = any = true;
      }
    }
    if (any) Changed();
  }

  // The two functions that read the per-step states: the waveform samples.

  /// Whether row values of role `index` from (window, iteration) replace what the row has.
  static bool Newer(const PendingRow& row, std::size_t index, std::int64_t window, int iteration) {
    return window > row.window[index] ||
           (window == row.window[index] && iteration > row.iteration[index]);
  }

  /// Counts the iterations of every window all three roles have left behind.
  void CountIterations(RunState& run, std::int64_t window, int iteration) {
    int& most = run.window_iterations[window];
    most = std::max(most, iteration);
    const std::int64_t behind =
        *std::min_element(run.newest_window.begin(), run.newest_window.end());
    for (auto it = run.window_iterations.begin();
         it != run.window_iterations.end() && it->first < behind;
         it = run.window_iterations.erase(it)) {
      if (it->first < 0) continue;  // the initial waveform
      ++run.windows_counted;
      run.iterations_counted += it->second;
    }
  }

  /// A waveform: q, q' (legs) or theta, theta' (crank) of each point go into the rows of those
  /// steps.
  void OnWaveform(Decoded&& m, const std::string& writer) {
    std::lock_guard lock(mutex_);
    RunState* run = RunOf(m.run_id);
    const int index = RoleIndex(m.role);
    if (run == nullptr || index < 0 || m.rows.empty()) return;
    const auto i = static_cast<std::size_t>(index);
    const auto window = static_cast<std::int64_t>(observe::NumberOf(m.rows.front(), "window"));
    const auto iteration = static_cast<int>(observe::NumberOf(m.rows.front(), "iteration"));
    std::int64_t last = -1;
    for (const Row& point : m.rows) {
      const auto step = static_cast<std::int64_t>(observe::NumberOf(point, "step"));
      PendingRow& row = run->pending[step];
      last = step;
      if (!Newer(row, i, window, iteration)) continue;
      switch (index) {
        case 0:
          row.point.left_q_rad = observe::NumberOf(point, "q_rad");
          row.point.left_qdot_rad_s = observe::NumberOf(point, "qdot_rad_s");
          break;
        case 1:
          row.point.right_q_rad = observe::NumberOf(point, "q_rad");
          row.point.right_qdot_rad_s = observe::NumberOf(point, "qdot_rad_s");
          break;
        default:
          row.point.crank_theta_rad = observe::NumberOf(point, "theta_rad");
          row.point.crank_omega_rad_s = observe::NumberOf(point, "omega_rad_s");
      }
      row.window[i] = window;
      row.iteration[i] = iteration;
    }
    run->newest_window[i] = std::max(run->newest_window[i], window);
    CountIterations(*run, window, iteration);
    AfterRecord(*run, i, last, writer);
  }

  /// After a batch of role `index` up to `last_step`: moves every complete row into the
  /// trajectory, and counts the arrival for steps/s.
  void AfterRecord(RunState& run, std::size_t index, std::int64_t last_step,
                   const std::string& writer) {
    ParticipantState& p = run.participants[index];
    p.seen = p.stepping = true;
    p.process = writer;
    p.last_step = std::max(p.last_step, last_step);
    const auto now = Clock::now();
    std::int64_t newest = run.points.empty() ? -1 : run.points.back().step;
    for (auto it = run.pending.begin(); it != run.pending.end();) {
      const PendingRow& row = it->second;
      // Final once every role has values and has moved on past their window (or is done).
      bool final_row = true;
      for (std::size_t r = 0; r < 3; ++r) {
        final_row = final_row && row.iteration[r] >= 0 &&
                    (run.newest_window[r] > row.window[r] || run.participants[r].done);
      }
      if (!final_row) {
        ++it;
        continue;
      }
      TrajectoryPoint point = row.point;
      point.step = it->first;
      point.t_s = static_cast<double>(point.step) * run.step_s;  // t_k = k h, as the recorder
      if (point.step > newest) {
        run.points.push_back(point);
        newest = point.step;
      } else {  // a late batch (BEST_EFFORT does not order): keep the rows sorted
        const auto at = std::lower_bound(
            run.points.begin(), run.points.end(), point.step,
            [](const TrajectoryPoint& a, std::int64_t step) { return a.step < step; });
        if (at == run.points.end() || at->step != point.step) run.points.insert(at, point);
      }
      it = run.pending.erase(it);
    }
    while (run.points.size() > kMaxPointsPerRun) run.points.pop_front();
    std::erase_if(run.pending,
                  [&](const auto& entry) { return entry.first < newest - kPendingHorizonSteps; });
    if (newest >= 0 && (!run.last_arrival || run.last_arrival->second != newest)) {
      if (!run.first_arrival) run.first_arrival = std::make_pair(now, newest);
      run.last_arrival = std::make_pair(now, newest);
      run.arrivals.emplace_back(now, newest);
      while (run.arrivals.size() > 2 && run.arrivals.front().first < now - kRateWindow) {
        run.arrivals.pop_front();
      }
    }
    Changed();
  }

  RunSnapshot Snapshot(const RunState& run) const {
    RunSnapshot s;
    s.run_id = run.run_id;
    s.scenario_name = run.scenario_name;
    s.scenario_json = run.scenario_json;
    s.step_count = run.step_count;
    s.step_s = run.step_s;
    s.t_end_s = run.t_end_s;
    s.geometry = run.geometry;
    s.first_seen_s = std::chrono::duration<double>(run.first_seen - start_).count();
    s.step = run.points.empty() ? -1 : run.points.back().step;
    s.t_s = run.points.empty() ? 0.0 : run.points.back().t_s;

    bool all_done = true, any_stepping = false, any_seen = false;
    std::string lost;
    for (std::size_t i = 0; i < run.participants.size(); ++i) {
      const ParticipantState& p = run.participants[i];
      all_done = all_done && p.done;
      any_stepping = any_stepping || p.stepping;
      any_seen = any_seen || p.seen;
      if (p.left_before_end) {
        lost += (lost.empty() ? "" : ", ") + RoleName(kAllRoles[i]);
      }
    }
    for (std::size_t i = 0; i < run.participants.size(); ++i) {
      const ParticipantState& p = run.participants[i];
      if (!p.seen) continue;
      ParticipantInfo info;
      info.role = RoleName(kAllRoles[i]);
      info.host = p.host;
      info.pid = p.pid;
      if (!p.host.empty()) info.addresses = observer_.RemoteAddresses(p.host, p.pid);
      info.last_step = p.last_step;
      if (p.done) {
        info.phase = "done";
      } else if (p.left) {
        info.phase = p.left_before_end ? "lost" : "stopped";
      } else if (p.stepping) {
        info.phase = "stepping";
      } else if (p.ready) {
        info.phase = "ready";
      } else {
        info.phase = "joined";
      }
      s.participants.push_back(info);
    }

    if (all_done) {
      s.status = "done";
    } else if (run.abort_reason) {
      s.status = "aborted";
      s.reason = *run.abort_reason;
    } else if (!lost.empty()) {
      s.status = "lost";
      s.reason = "lost " + lost + " (its process left before its last step)";
    } else if (run.orchestrator_left) {
      s.status = "lost";
      s.reason = "the orchestrator left before the end of the run";
    } else if (any_stepping) {
      s.status = "stepping";
    } else if (any_seen) {
      s.status = "joining";
    } else {
      s.status = "configured";
    }

    if (run.windows_counted > 0) {
      s.iterations_per_window =
          static_cast<double>(run.iterations_counted) / static_cast<double>(run.windows_counted);
    }

    // Steps/s: over the last kRateWindow while the run goes on, over the whole run once over.
    std::optional<std::pair<Clock::time_point, std::int64_t>> from, to;
    if (s.status == "stepping" && run.arrivals.size() >= 2) {
      from = run.arrivals.front();
      to = run.arrivals.back();
    } else if (run.first_arrival && run.last_arrival) {
      from = run.first_arrival;
      to = run.last_arrival;
    }
    const bool over = s.status != "stepping" && s.status != "joining" && s.status != "configured";
    const bool enough_seen = !over || run.step_count <= 0 ||
                             (from && to && 10 * (to->second - from->second) >= run.step_count);
    if (from && to && to->first > from->first && to->second > from->second && enough_seen) {
      s.steps_per_s = static_cast<double>(to->second - from->second) /
                      std::chrono::duration<double>(to->first - from->first).count();
      s.real_time_factor = *s.steps_per_s * run.step_s;
    }
    return s;
  }

  const std::string run_filter_;
  const Clock::time_point start_;
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::uint64_t version_ = 1;
  bool closed_ = false;
  std::map<std::string, RunState> runs_;
  observe::Observer observer_;  // after everything its handlers write to
};

DashboardObserver::DashboardObserver(const DdsOptions& dds) : impl_(std::make_unique<Impl>(dds)) {}
DashboardObserver::~DashboardObserver() = default;

std::vector<RunSnapshot> DashboardObserver::Runs() const { return impl_->Runs(); }

std::vector<TrajectoryPoint> DashboardObserver::Points(const std::string& run_id,
                                                       std::int64_t after_step,
                                                       std::size_t max_points) const {
  return impl_->Points(run_id, after_step, max_points);
}

std::uint64_t DashboardObserver::WaitForChange(std::uint64_t version,
                                               std::chrono::milliseconds timeout) const {
  return impl_->WaitForChange(version, timeout);
}

void DashboardObserver::Close() { impl_->Close(); }

}  // namespace kneecosim::dashboard
