// kneecosim-left-leg: the left leg as its own process over DDS (process/participant_main.h).

#include <memory>

#include "left_leg/left_leg.h"
#include "process/participant_main.h"

int main(int argc, char** argv) {
  using namespace kneecosim;
  return ParticipantMain(Role::kLeftLeg, argc, argv, [](const Scenario& scenario) {
    return std::make_unique<LeftLegParticipant>(scenario);
  });
}
