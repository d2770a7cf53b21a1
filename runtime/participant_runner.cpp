#include "runtime/participant_runner.h"

#include <fmt/format.h>

#include <algorithm>
#include <vector>

#include "model/errors.h"

namespace kneecosim {

void RunParticipant(Participant& participant, ParticipantEndpoint& endpoint,
                    std::int64_t step_count) {
  InputStore store;
  const std::vector<InputKey> initial_keys = participant.InitialInputs();
  endpoint.AwaitInputs(-1, initial_keys, store);
  const std::vector<Sample> initial = participant.Initialize(store);
  endpoint.Publish(initial);
  for (std::int64_t step = 0; step < step_count; ++step) {
    const std::vector<InputKey> keys = participant.RequiredInputs(step);
    endpoint.AwaitInputs(step, keys, store);
    std::vector<Sample> outputs;
    try {
      outputs = participant.Step(step, store);
    } catch (const SolverError& error) {
      throw SolverError(fmt::format("{} (step {})", error.what(), step));
    }
    endpoint.Publish(outputs);
    const auto oldest = std::min_element(
        keys.begin(), keys.end(), [](const auto& a, const auto& b) { return a.step < b.step; });
    if (oldest != keys.end()) store.DiscardBefore(oldest->step);
  }
}

}  // namespace kneecosim
