#pragma once
/// @file
/// A participant in its own process: the window driver (runtime/window_driver.h) over a
/// transport endpoint. The endpoint only moves waveforms and grants; every decision is the
/// driver's, so a participant over DDS computes exactly what it computes in-process.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "runtime/participant.h"
#include "runtime/waveform.h"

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

/// Runs `participant` through every window of `scenario` over `endpoint`, going back to a
/// restart point whenever the endpoint says so; returns once the orchestrator says the run is
/// complete.
void RunParticipant(Participant& participant, ParticipantEndpoint& endpoint,
                    const Scenario& scenario);

}  // namespace kneecosim
