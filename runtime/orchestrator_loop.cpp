#include "runtime/orchestrator_loop.h"

#include <fmt/format.h>

#include <algorithm>
#include <memory>
#include <optional>
#include <thread>

#include "model/errors.h"

namespace kneecosim {

using Clock = std::chrono::steady_clock;

namespace {

Clock::duration Seconds(double seconds) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
}

/// Progress lines every this many rows (and at the end).
constexpr std::int64_t kProgressRows = 256;

/// The loop's state between two waits.
class Orchestrator {
 public:
  Orchestrator(const Scenario& scenario, OrchestratorEndpoint& endpoint, const StepIo& io,
               const OrchestratorRules& rules)
      : scenario_(scenario),
        endpoint_(endpoint),
        io_(io),
        rules_(rules),
        plan_(scenario),
        step_count_(scenario.StepCount()),
        last_step_(step_count_ - 1),
        first_(io.resume != nullptr ? io.resume->point.step : 0),
        lead_(GrantLead(scenario, rules.grant_lead)) {}

  SteppingStats Run() {
    try {
      return Loop();
    } catch (...) {
      if (recorder_) recorder_->FinalCheckpoint();  // kneecosim resume goes on from it
      throw;
    }
  }

 private:
  /// `wanted` capped by the pace: the steps that may have been taken by now.
  std::int64_t Paced(std::int64_t wanted) const {
    if (rules_.pace <= 0.0) return wanted;
    const double elapsed = std::chrono::duration<double>(Clock::now() - pace_start_).count();
    return std::min(wanted, paced_from_ + PacedGrant(scenario_, rules_.pace, elapsed) - 1);
  }

  /// (Re)starts stepping from row `from` (pacing counts from there) with a new recorder.
  void StartFrom(std::int64_t from, const RecorderCheckpoint* checkpoint) {
    recorder_ =
        std::make_unique<WindowRecorder>(scenario_, plan_, io_.sink, io_.checkpoint, checkpoint);
    pace_start_ = Clock::now();
    paced_from_ = from;
    granted_ = Paced(std::min(from + lead_ - 1, last_step_));
    endpoint_.Grant(granted_);
    progress_deadline_ = NoProgressDeadline();
  }

  Clock::time_point NoProgressDeadline() const {
    return rules_.step_timeout_s > 0 ? Clock::now() + Seconds(rules_.step_timeout_s)
                                     : Clock::time_point::max();
  }

  /// The wall time at which the pace allows the next grant, if the pace holds the grant back.
  std::optional<Clock::time_point> NextPacedGrant() const {
    if (rules_.pace <= 0.0 || granted_ >= last_step_) return std::nullopt;
    const double next_s = PacedWallTime(scenario_, rules_.pace,
                                        granted_ + 1 - paced_from_ + PaceGranularity(scenario_));
    return PacedDeadline(pace_start_, next_s);
  }

  SteppingStats Loop() {
    const auto loop_start = Clock::now();
    if (io_.resume != nullptr) endpoint_.Rollback(io_.resume->point);
    StartFrom(first_, io_.resume);
    std::int64_t reported = 0;
    std::vector<Waveform> arrived;
    auto wake_at = Clock::now();  // the first wait only takes what is there
    std::int64_t wake_row = 0;
    std::int64_t complete_rows = 0;
    while (true) {
      arrived.clear();
      const EndpointWake wake = endpoint_.Await(arrived, wake_at, wake_row);
      const std::int64_t before = recorder_->next_row();
      const int iteration_before = recorder_->iteration();
      for (const Waveform& waveform : arrived) recorder_->Add(waveform);
      const std::int64_t next = recorder_->next_row();
      complete_rows = std::max(complete_rows, next);
      if (next != before || recorder_->iteration() != iteration_before) {
        progress_deadline_ = NoProgressDeadline();
      }
      if (recorder_->done()) break;
      // Keep the grant `lead` steps ahead of the last complete row; regrant every half lead, so
      // that the grant costs one message per lead / 2 steps.
      bool regranted = false;
      if (granted_ < last_step_ && next - 1 + lead_ / 2 >= granted_) {
        const std::int64_t wanted = Paced(std::min(next - 1 + lead_, last_step_));
        if (wanted > granted_) {
          granted_ = wanted;
          endpoint_.Grant(granted_);
          regranted = true;
        }
      }
      if (io_.progress && (next - reported >= kProgressRows || next > step_count_)) {
        reported = next;
        io_.progress(
            {std::max<std::int64_t>(next - 1, 0), recorder_->window(), recorder_->iteration()});
      }
      if (std::vector<Role> lost = endpoint_.Lost(complete_rows); !lost.empty()) {
        // Roll back to the newest restart point the recorder passed (t = 0 if none yet).
        const std::optional<RecorderCheckpoint> checkpoint = recorder_->latest_checkpoint();
        endpoint_.Replace(std::move(lost), checkpoint ? &*checkpoint : nullptr, granted_);
        StartFrom(checkpoint ? checkpoint->point.step : 0, checkpoint ? &*checkpoint : nullptr);
        wake_at = Clock::now();
        continue;
      }
      const std::optional<Clock::time_point> paced_grant = NextPacedGrant();
      if (wake == EndpointWake::kIdle && arrived.empty() && !regranted) {
        // Nothing can come: only the clock can move a paced run on; anything else is a stall.
        const std::int64_t wanted = std::min(next - 1 + lead_, last_step_);
        if (paced_grant && Paced(wanted) < wanted && granted_ >= Paced(wanted)) {
          if (io_.pace_wait) {
            io_.pace_wait(*paced_grant);
          } else {
            std::this_thread::sleep_until(*paced_grant);
          }
          wake_at = Clock::now();
          continue;
        }
        throw ProtocolError(fmt::format("{} stalled: {}; {}", rules_.run_name, endpoint_.Waiting(),
                                        recorder_->Missing()));
      }
      if (wake == EndpointWake::kDeadline && arrived.empty() &&
          Clock::now() >= progress_deadline_) {
        throw ProtocolError(fmt::format("no progress for {} s in {}: {}", rules_.step_timeout_s,
                                        rules_.run_name, recorder_->Missing()));
      }
      wake_row = granted_ < last_step_ ? std::max(next, granted_ - lead_ / 2 + 1) : step_count_;
      // Paced: wake up for the next grant's wall time as well.
      wake_at = progress_deadline_;
      if (paced_grant) {
        wake_at = std::min(wake_at, *paced_grant);
        if (rules_.step_timeout_s > 0) {
          progress_deadline_ =
              std::max(progress_deadline_, wake_at + Seconds(rules_.step_timeout_s));
        }
      }
    }
    const std::chrono::duration<double> elapsed = Clock::now() - loop_start;
    if (io_.progress) io_.progress({step_count_, recorder_->window(), recorder_->iteration()});
    const SchemeStats stats = recorder_->stats();
    // Every row is in: the participants may leave (a grant of step_count says so).
    endpoint_.Grant(step_count_);
    endpoint_.Finish();
    return {step_count_, elapsed.count(), stats, first_};
  }

  const Scenario& scenario_;
  OrchestratorEndpoint& endpoint_;
  const StepIo& io_;
  const OrchestratorRules& rules_;
  const CouplingPlan plan_;
  const std::int64_t step_count_;
  const std::int64_t last_step_;
  const std::int64_t first_;
  const std::int64_t lead_;
  std::unique_ptr<WindowRecorder> recorder_;
  std::int64_t granted_ = -1;
  Clock::time_point pace_start_;  ///< pacing restarts at a rollback
  std::int64_t paced_from_ = 0;   ///< the step stepping (re)started at
  Clock::time_point progress_deadline_;
};

}  // namespace

std::int64_t GrantLead(const Scenario& scenario, std::int64_t grant_lead) {
  return std::max(std::max<std::int64_t>(grant_lead, 1), 3 * scenario.WindowSteps());
}

SteppingStats RunOrchestrator(const Scenario& scenario, OrchestratorEndpoint& endpoint,
                              const StepIo& io, const OrchestratorRules& rules) {
  return Orchestrator(scenario, endpoint, io, rules).Run();
}

}  // namespace kneecosim
