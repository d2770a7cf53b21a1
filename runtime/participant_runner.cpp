#include "runtime/participant_runner.h"

#include "runtime/window_driver.h"

namespace kneecosim {

void RunParticipant(Participant& participant, ParticipantEndpoint& endpoint,
                    const Scenario& scenario) {
  const CouplingPlan plan(scenario);
  WaveformStore store(scenario, plan);
  ParticipantDriver driver(participant, scenario, plan, store);
  const auto waiting = [&driver](std::int64_t granted) { return driver.Waiting(granted); };
  std::int64_t granted = endpoint.AwaitChange(store, waiting);
  while (true) {
    for (const Waveform& waveform : driver.Advance(granted)) endpoint.Publish(waveform);
    if (driver.done()) return;
    granted = endpoint.AwaitChange(store, waiting);
  }
}

}  // namespace kneecosim
