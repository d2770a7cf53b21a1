#pragma once
/// @file
/// The in-process transport: the same endpoints as DDS (a ParticipantEndpoint for each
/// participant, the OrchestratorEndpoint for the orchestrator's loop), over memory and on one
/// thread. Each participant runs a ParticipantLoop, the loop it runs in its own process over DDS
/// (runtime/participant_runner.h); where RunParticipant waits for its endpoint, the bus takes a
/// turn of every participant whose endpoint holds a change, until none does. A waveform goes to
/// the stores of the participants that hear its role (CouplingPlan::HeardRoles) and to the
/// orchestrator.
///
/// Unlike a network, the bus knows when nothing can arrive any more (no participant has
/// anything to take): Await then says kIdle, and the orchestrator reports the stall at once,
/// naming what each participant waits for.

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "runtime/orchestrator_loop.h"
#include "runtime/participant.h"
#include "runtime/participant_runner.h"

namespace kneecosim {

class InProcessBus final : public OrchestratorEndpoint {
 public:
  InProcessBus(const Scenario& scenario, std::vector<std::unique_ptr<Participant>> participants);
  ~InProcessBus() override;
  InProcessBus(const InProcessBus&) = delete;
  InProcessBus& operator=(const InProcessBus&) = delete;

  // OrchestratorEndpoint
  void Grant(std::int64_t until_step) override;
  void Rollback(const RestartPoint& point) override;
  /// Takes turns of the participants until none has anything to take, or every role has sent
  /// its samples of `wake_row`; never waits. A participant's error is thrown from here.
  EndpointWake Await(std::vector<Waveform>& arrived, std::chrono::steady_clock::time_point wake_at,
                     std::int64_t wake_row) override;
  std::vector<Role> Lost(std::int64_t) override { return {}; }
  /// Never called: an in-process participant is never lost (it throws ProtocolError).
  void Replace(std::vector<Role> lost, const RecorderCheckpoint* checkpoint,
               std::int64_t granted) override;
  std::string Waiting() const override;
  /// Takes the participants' last turns (they learn the run is complete).
  void Finish() override;

 private:
  /// One participant's side of the bus.
  class Endpoint;
  void Deliver(const Endpoint& from, const Waveform& waveform);
  /// One turn of every participant with a change; false if none had one.
  bool Turn();

  const Scenario& scenario_;
  const CouplingPlan plan_;
  std::vector<std::unique_ptr<Participant>> participants_;
  std::vector<std::unique_ptr<Endpoint>> endpoints_;
  std::vector<std::unique_ptr<ParticipantLoop>> loops_;
  std::vector<Waveform> outbox_;  ///< to the orchestrator
  /// The newest step each role has published.
  std::array<std::int64_t, 3> latest_step_{-1, -1, -1};
};

}  // namespace kneecosim
