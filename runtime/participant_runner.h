#pragma once
/// @file
/// A participant in its own process: the window driver (runtime/window_driver.h) over a
/// transport endpoint. The endpoint only moves waveforms and grants; every decision is the
/// driver's, so a participant over DDS computes exactly what it computes in-process.

#include <cstdint>
#include <functional>
#include <string>

#include "runtime/participant.h"
#include "runtime/waveform.h"

namespace kneecosim {

/// What a participant's loop needs of a transport.
class ParticipantEndpoint {
 public:
  virtual ~ParticipantEndpoint() = default;
  /// Sends a waveform to the other participants and the orchestrator.
  virtual void Publish(const Waveform& waveform) = 0;
  /// Moves every waveform received since the last call into `store` and returns the grant
  /// (steps up to and including it may be taken). If nothing arrived and the grant did not
  /// grow, waits for that first. Throws ProtocolError on timeout (naming `waiting()`), abort,
  /// stop request or a lost orchestrator.
  virtual std::int64_t AwaitChange(
      WaveformStore& store, const std::function<std::string(std::int64_t granted)>& waiting) = 0;
};

/// Runs `participant` through every window of `scenario` over `endpoint`.
void RunParticipant(Participant& participant, ParticipantEndpoint& endpoint,
                    const Scenario& scenario);

}  // namespace kneecosim
