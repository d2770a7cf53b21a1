#pragma once
/// @file
/// The DDS orchestrator as a Stepper for RecordRun, so that a DDS run writes trajectory.csv,
/// run.json and the plots exactly as an in-process run does.

#include <cstdint>
#include <vector>

#include "dds/orchestrator_node.h"
#include "orchestrator/run_recorder.h"
#include "runtime/orchestrator_loop.h"  // kDefaultGrantLead

namespace kneecosim {

/// A Stepper that steps `orchestrator` (already joined by `participants`) and fills run.json's
/// participants (role, host, pid) and DDS fields. On failure it tells the participants (abort)
/// before rethrowing.
Stepper DdsStepper(DdsOrchestrator& orchestrator, std::vector<JoinedParticipant> participants,
                   const DdsOptions& options, std::int64_t grant_lead);

/// Stepper for one point of a sweep run by `kneecosim run --transport dds`: this process is the
/// orchestrator (with a fresh run id per point, ending in -p<point_index>, so that points run at
/// the same time never share one) and spawns the three participant executables found next to
/// it, reaping them before it returns.
Stepper LocalDdsStepper(const Scenario& scenario, const DdsOptions& options,
                        std::int64_t grant_lead, std::size_t point_index);

}  // namespace kneecosim
