#pragma once
/// @file
/// The participant objects of each role, for the in-process bus and for the role executables.

#include <memory>
#include <vector>

#include "runtime/participant.h"

namespace kneecosim {

std::unique_ptr<Participant> MakeParticipant(Role role, const Scenario& scenario);

/// Left leg, right leg, crank.
std::vector<std::unique_ptr<Participant>> MakeParticipants(const Scenario& scenario);

}  // namespace kneecosim
