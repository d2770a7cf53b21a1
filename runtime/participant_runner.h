#pragma once
/// @file
/// The loop every participant runs, whatever the transport: wait for the inputs of step k
/// (matched by role and step), step, publish the outputs stamped k + 1.

#include <cstdint>
#include <span>

#include "runtime/input_store.h"
#include "runtime/participant.h"

namespace kneecosim {

/// What a participant's loop needs of a transport.
class ParticipantEndpoint {
 public:
  virtual ~ParticipantEndpoint() = default;
  /// Sends samples to the other participants and the orchestrator.
  virtual void Publish(std::span<const Sample> samples) = 0;
  /// Returns once every key is in `store` and the orchestrator has granted `step` (step -1 is
  /// initialisation). Moves received samples into `store`. Throws ProtocolError (naming who is
  /// missing) on timeout or abort.
  virtual void AwaitInputs(std::int64_t step, std::span<const InputKey> keys,
                           InputStore& store) = 0;
};

/// Runs `participant` for `step_count` macro steps over `endpoint`.
void RunParticipant(Participant& participant, ParticipantEndpoint& endpoint,
                    std::int64_t step_count);

}  // namespace kneecosim
