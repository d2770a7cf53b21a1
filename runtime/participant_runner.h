#pragma once
/// @file
/// A participant in its own process: the window driver (runtime/window_driver.h) over a
/// transport endpoint. The endpoint only moves waveforms and grants; every decision is the
/// driver's, so a participant over DDS computes exactly what it computes in-process.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "runtime/participant.h"
#include "runtime/waveform.h"
#include "runtime/window_driver.h"

namespace kneecosim {

/// What AwaitChange brings.
struct EndpointChange {
  /// Steps up to and including it may be taken (-2: none yet; scenario.StepCount(): the run is
  /// complete, every row recorded: the participant may leave).
  std::int64_t granted = -2;
  /// Set: every participant goes on from here (a participant was replaced, or the run resumed);
  /// the store must be Reset to it and the driver restarted at its window before anything else.
  /// Waveforms computed before it are dropped by the endpoint.
  std::optional<RestartPoint> restart;
};

/// What a participant's loop needs of a transport.
class ParticipantEndpoint {
 public:
  virtual ~ParticipantEndpoint() = default;
  /// Sends a waveform to the other participants and the orchestrator.
  virtual void Publish(const Waveform& waveform) = 0;
  /// Returns a rollback if one came (nothing else is moved then); else moves every waveform
  /// received since the last call into `store` and returns the grant. If nothing arrived and
  /// the grant did not grow, waits for that first. Throws ProtocolError on timeout (naming
  /// `waiting()`), abort, stop request or a lost orchestrator.
  virtual EndpointChange AwaitChange(
      WaveformStore& store, const std::function<std::string(std::int64_t granted)>& waiting) = 0;
};

/// A participant's side of a run, one endpoint change at a time: what RunParticipant does
/// between two waits. Over DDS RunParticipant drives it in the participant's process; the
/// in-process bus drives the same object from its own loop (runtime/inprocess_bus.h).
class ParticipantLoop {
 public:
  ParticipantLoop(Participant& participant, const Scenario& scenario);
  ParticipantLoop(const ParticipantLoop&) = delete;
  ParticipantLoop& operator=(const ParticipantLoop&) = delete;

  /// What the endpoint fills with every waveform it received.
  WaveformStore& store() { return store_; }
  /// Goes on from a rollback if `change` brings one, then integrates what the store and the
  /// grant allow. Returns the waveforms to publish, in order.
  std::vector<Waveform> Take(const EndpointChange& change);
  /// True once the orchestrator said the run is complete and every window is done.
  bool finished() const { return granted_ >= complete_ && driver_.done(); }
  /// What the participant waits for, for the endpoint's timeout messages.
  std::string Waiting(std::int64_t granted) const;
  Role role() const { return role_; }

 private:
  const Role role_;
  const std::int64_t complete_;
  const CouplingPlan plan_;
  WaveformStore store_;
  ParticipantDriver driver_;
  std::int64_t granted_ = -2;
};

/// Runs `participant` through every window of `scenario` over `endpoint` (a ParticipantLoop
/// between waits), going back to a restart point whenever the endpoint says so; returns once the
/// orchestrator says the run is complete.
void RunParticipant(Participant& participant, ParticipantEndpoint& endpoint,
                    const Scenario& scenario);

}  // namespace kneecosim
