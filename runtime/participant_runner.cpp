#include "runtime/participant_runner.h"

#include <algorithm>

namespace kneecosim {

ParticipantLoop::ParticipantLoop(Participant& participant, const Scenario& scenario)
    : role_(participant.role()),
      complete_(scenario.StepCount()),
      plan_(scenario),
      store_(scenario, plan_),
      driver_(participant, scenario, plan_, store_) {}

std::string ParticipantLoop::Waiting(std::int64_t granted) const {
  return driver_.done() ? std::string("the orchestrator's word that every row is recorded")
                        : driver_.Waiting(granted);
}

std::vector<Waveform> ParticipantLoop::Take(const EndpointChange& change) {
  if (change.restart) {
    store_.Reset(*change.restart);
    driver_.RestartAt(change.restart->window);
  }
  granted_ = change.granted;
  // The orchestrator may say "complete" before this participant's store knows the last
  // window's decision: it then goes on until it does.
  if (finished()) return {};
  return driver_.Advance(std::min(change.granted, complete_ - 1));
}

void RunParticipant(Participant& participant, ParticipantEndpoint& endpoint,
                    const Scenario& scenario) {
  ParticipantLoop loop(participant, scenario);
  const auto waiting = [&loop](std::int64_t granted) { return loop.Waiting(granted); };
  while (!loop.finished()) {
    const EndpointChange change = endpoint.AwaitChange(loop.store(), waiting);
    for (const Waveform& waveform : loop.Take(change)) endpoint.Publish(waveform);
  }
}

}  // namespace kneecosim
