// kneecosim-crank: the crank as its own process over DDS (process/participant_main.h).

#include <memory>

#include "crank/crank_participant.h"
#include "process/participant_main.h"

int main(int argc, char** argv) {
  using namespace kneecosim;
  return ParticipantMain(Role::kCrank, argc, argv, [](const Scenario& scenario) {
    return std::make_unique<CrankParticipant>(scenario);
  });
}
