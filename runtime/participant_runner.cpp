#include "runtime/participant_runner.h"

#include <algorithm>

#include "runtime/window_driver.h"

namespace kneecosim {

void RunParticipant(Participant& participant, ParticipantEndpoint& endpoint,
                    const Scenario& scenario) {
  const CouplingPlan plan(scenario);
  WaveformStore store(scenario, plan);
  ParticipantDriver driver(participant, scenario, plan, store);
  const auto waiting = [&driver](std::int64_t granted) {
    return driver.done() ? std::string("the orchestrator's word that every row is recorded")
                         : driver.Waiting(granted);
  };
  const std::int64_t complete = scenario.StepCount();
  while (true) {
    EndpointChange change = endpoint.AwaitChange(store, waiting);
    if (change.restart) {
      store.Reset(*change.restart);
      driver.RestartAt(change.restart->window);
    }
    if (change.granted >= complete && driver.done()) return;
    for (const Waveform& waveform : driver.Advance(std::min(change.granted, complete - 1))) {
      endpoint.Publish(waveform);
    }
    // The orchestrator may have said "complete" before this participant's store knew the last
    // window's decision.
    if (change.granted >= complete && driver.done()) return;
  }
}

}  // namespace kneecosim
