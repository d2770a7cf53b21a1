// kneecosim-right-leg: the right leg as its own process over DDS (process/participant_main.h).

#include <memory>

#include "process/participant_main.h"
#include "right_leg/right_leg.h"

int main(int argc, char** argv) {
  using namespace kneecosim;
  return ParticipantMain(Role::kRightLeg, argc, argv, [](const Scenario& scenario) {
    return std::make_unique<RightLegParticipant>(scenario);
  });
}
