#pragma once
/// @file
/// The orchestrator's DDS side. It publishes the run configuration (durable), acknowledges
/// exactly one participant per role (checking protocol version and build id), waits until all
/// three are ready, then grants steps a window ahead and records the state samples into
/// trajectory rows. It is not on the critical path: participants advance as soon as they hold
/// their inputs, and the orchestrator only keeps the grant `grant_lead` steps ahead of the
/// last complete row.

#include <cstdint>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dds/dds_options.h"
#include "runtime/lockstep.h"
#include "runtime/roster.h"
#include "runtime/scenario.h"

namespace kneecosim {

/// Counters for run.json.
/// State samples a participant ignored (reported in its done message).
struct IgnoredSamples {
  std::int64_t foreign = 0;         ///< of other runs
  std::int64_t unknown_writer = 0;  ///< of this run, from a writer not in the roster
};

struct OrchestratorCounters {
  std::int64_t foreign_samples = 0;  ///< samples of other runs ignored
  std::int64_t grants = 0;           ///< grant samples published
  /// Record samples of this run from a process that is not the accepted participant of the role.
  std::int64_t unknown_writer_samples = 0;
  /// What each participant that said done ignored of its state inputs.
  std::map<Role, IgnoredSamples> participants;
};

class DdsOrchestrator {
 public:
  /// Creates the DDS entities and publishes the run configuration. `options.run_id` must be set.
  DdsOrchestrator(const DdsOptions& options, const Scenario& scenario, std::int64_t grant_lead);
  ~DdsOrchestrator();
  DdsOrchestrator(const DdsOrchestrator&) = delete;
  DdsOrchestrator& operator=(const DdsOrchestrator&) = delete;

  /// Waits up to options.join_timeout_s for exactly one participant of each role, ready and
  /// matched (with `resume`, they are told to start from the rollback Step publishes). Throws
  /// ProtocolError naming the missing roles, a duplicate role (both processes), or a participant of
  /// another protocol version or build, after publishing an abort with that reason (and refusing
  /// every announce still unanswered).
  std::vector<JoinedParticipant> Join(bool resume = false);

  /// Steps the run (after Join): every row, in step order, to io.sink, from io.resume if set
  /// (then every participant starts from its rollback). A lost participant is replaced up to
  /// options.restarts times: the orchestrator waits options.rejoin_timeout_s for a process of
  /// its role to announce, then every participant rolls back to the newest restart point; each
  /// restart is listed in extra["restarts"]. Throws ProtocolError on a participant's abort, a
  /// lost participant not replaced, or no progress for options.step_timeout_s.
  SteppingStats Step(const StepIo& io, nlohmann::ordered_json& extra);

  /// Tells every participant the run is over (bounded wait for acknowledgement; never throws).
  void Abort(const std::string& reason);

  /// Thread-safe: makes the current (or next) wait throw ProtocolError(reason).
  void RequestStop(const std::string& reason);

  OrchestratorCounters counters() const;

  /// The participants in the run now (after Join; after a restart, the replacements). Call it
  /// from the thread that steps.
  std::vector<JoinedParticipant> Participants() const;

  /// The IPv4 addresses `participant` announced in DDS discovery (its UDPv4 unicast locators;
  /// empty if it uses no UDP), for run.json: on several hosts they tell the processes apart.
  std::vector<std::string> Addresses(const JoinedParticipant& participant) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kneecosim
