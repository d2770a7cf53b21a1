#pragma once
/// @file
/// The main of every participant executable (kneecosim-left-leg, kneecosim-right-leg,
/// kneecosim-crank):
///   kneecosim-<role> [--domain N] [--run-id ID] [--dds-transport udp|default|shm]
///                    [--join-timeout S] [--step-timeout S]
/// It announces itself, receives the run configuration from the orchestrator over DDS, steps
/// when granted and exits 0 when the run ends; 1 when the run fails (the reason on stderr, e.g.
/// a lost orchestrator, within 2 s), 2 on a bad command line.

#include "dds/participant_node.h"

namespace kneecosim {

int ParticipantMain(Role role, int argc, char** argv, const ParticipantFactory& factory);

}  // namespace kneecosim
