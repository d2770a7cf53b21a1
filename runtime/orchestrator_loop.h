#pragma once
/// @file
/// The orchestrator, written once for every transport (docs/design.md, "One orchestrator"): it
/// keeps the grant `lead` steps ahead of the last complete trajectory row, paces the grant in
/// wall time, records the converged waveforms into rows (WindowRecorder), detects a stall, and
/// after a lost participant was replaced goes on from the newest restart point. It is not on the
/// critical path: participants step as soon as their inputs are in and the grant covers them.
///
/// A transport implements OrchestratorEndpoint: the in-process bus (runtime/inprocess_bus.h)
/// and the DDS orchestrator node (dds/orchestrator_node.h) only move grants, waveforms and
/// rollbacks; every rule is here.

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "runtime/lockstep.h"
#include "runtime/waveform.h"
#include "runtime/window_driver.h"

namespace kneecosim {

/// Steps granted ahead of the last complete row, at the least (`--grant-lead`): the lead is
/// max(this, 3 W), W the window's steps (GrantLead).
inline constexpr std::int64_t kDefaultGrantLead = 128;

/// How far ahead of the last complete row participants may run: at least three windows (a
/// participant that reads only converged windows, the right leg on the tau link, may work a
/// window behind the others) and at least `grant_lead` steps.
std::int64_t GrantLead(const Scenario& scenario, std::int64_t grant_lead);

/// The rules one orchestrator follows.
struct OrchestratorRules {
  std::int64_t grant_lead = kDefaultGrantLead;  ///< as GrantLead
  double pace = 0.0;  ///< at most this many simulated s per wall s (0: as fast as possible)
  /// No new row and no new iteration for this long fails the run (0: a transport that knows
  /// when nothing can come, the in-process bus, reports a stall at once instead).
  double step_timeout_s = 0.0;
  std::string run_name = "in-process run";  ///< "run <id>" in messages
};

/// What the wait for news brought.
enum class EndpointWake {
  kChanged,   ///< waveforms arrived, or something else the loop must look at (a loss)
  kDeadline,  ///< the wait's deadline passed with nothing new
  kIdle,      ///< nothing can arrive: every participant waits for the orchestrator (a stall)
};

/// What the orchestrator's loop needs of a transport.
class OrchestratorEndpoint {
 public:
  virtual ~OrchestratorEndpoint() = default;
  /// Steps up to and including `until_step` may be taken; scenario.StepCount(): every row is
  /// recorded, the participants may leave.
  virtual void Grant(std::int64_t until_step) = 0;
  /// Every participant goes on from `point` (a resumed run, before its first grant).
  virtual void Rollback(const RestartPoint& point) = 0;
  /// Moves the waveforms received since the last call into `arrived`; if there are none, waits
  /// for them until `wake_at`. A transport may sleep until every role has sent its samples of
  /// step `wake_row` (the loop regrants no sooner). Throws ProtocolError on a stop request or a
  /// participant's abort.
  virtual EndpointWake Await(std::vector<Waveform>& arrived,
                             std::chrono::steady_clock::time_point wake_at,
                             std::int64_t wake_row) = 0;
  /// The roles whose participant was lost (left or silent before it was done); `complete_rows`:
  /// the rows recorded so far, for the message of a loss.
  virtual std::vector<Role> Lost(std::int64_t complete_rows) = 0;
  /// Replaces the `lost` participants and rolls every participant back to `checkpoint` (null:
  /// t = 0); the survivors are kept waiting at grant `granted`. Throws ProtocolError naming the
  /// loss if it cannot (no restarts left, no replacement in time).
  virtual void Replace(std::vector<Role> lost, const RecorderCheckpoint* checkpoint,
                       std::int64_t granted) = 0;
  /// What the participants wait for ("" if the transport cannot tell), for a stall's message.
  virtual std::string Waiting() const = 0;
  /// After the last grant: waits (bounded) for every participant to end its loop.
  virtual void Finish() = 0;
};

/// Steps the run over `endpoint`: every row, in step order, to io.sink, from io.resume if set.
/// Throws ProtocolError on a stall (no progress), the endpoint's errors, ConvergenceError when a
/// window fails; the newest restart point goes to io.checkpoint as the final one first.
SteppingStats RunOrchestrator(const Scenario& scenario, OrchestratorEndpoint& endpoint,
                              const StepIo& io, const OrchestratorRules& rules);

}  // namespace kneecosim
