#include "orchestrator/participants.h"

#include "crank/crank_participant.h"
#include "left_leg/left_leg.h"
#include "right_leg/right_leg.h"

namespace kneecosim {

std::unique_ptr<Participant> MakeParticipant(Role role, const Scenario& scenario) {
  switch (role) {
    case Role::kLeftLeg:
      return std::make_unique<LeftLegParticipant>(scenario);
    case Role::kRightLeg:
      return std::make_unique<RightLegParticipant>(scenario);
    case Role::kCrank:
      return std::make_unique<CrankParticipant>(scenario);
  }
  return nullptr;
}

std::vector<std::unique_ptr<Participant>> MakeParticipants(const Scenario& scenario) {
  std::vector<std::unique_ptr<Participant>> participants;
  for (const Role role : kAllRoles) participants.push_back(MakeParticipant(role, scenario));
  return participants;
}

}  // namespace kneecosim
