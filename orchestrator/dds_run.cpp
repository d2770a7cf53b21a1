#include "orchestrator/dds_run.h"

#include <fmt/format.h>

#include "model/errors.h"
#include "orchestrator/launcher.h"

namespace kneecosim {

namespace {

/// The orchestrator's counters into run.json; the participants' as far as their done came.
void RecordCounters(const OrchestratorCounters& counters, nlohmann::ordered_json& extra) {
  extra["grants"] = counters.grants;
  extra["foreign_samples_ignored"] = counters.foreign_samples;
  extra["unknown_writer_samples_ignored"] = counters.unknown_writer_samples;
  nlohmann::ordered_json participants = nlohmann::ordered_json::object();
  for (const auto& [role, ignored] : counters.participants) {
    participants[RoleName(role)] = {{"foreign_samples_ignored", ignored.foreign},
                                    {"unknown_writer_samples_ignored", ignored.unknown_writer}};
  }
  extra["participants_samples_ignored"] = participants;
}

}  // namespace

Stepper DdsStepper(DdsOrchestrator& orchestrator, std::vector<JoinedParticipant> participants,
                   const DdsOptions& options, std::int64_t grant_lead) {
  return [&orchestrator, participants = std::move(participants), options, grant_lead](
             const StepIo& io, nlohmann::ordered_json& participants_json,
             nlohmann::ordered_json& extra) {
    const auto list = [&](const std::vector<JoinedParticipant>& joined) {
      participants_json = nlohmann::ordered_json::array();
      for (const JoinedParticipant& p : joined) {
        participants_json.push_back({{"role", RoleName(p.role)},
                                     {"host", p.host},
                                     {"pid", p.pid},
                                     {"addresses", orchestrator.Addresses(p)}});
      }
    };
    list(participants);
    extra["dds_domain"] = options.domain_id;
    extra["dds_transport"] = DdsTransportName(options.transport);
    extra["dds_security"] = !options.security_dir.empty();
    extra["dds_discovery"] =
        options.discovery_server.empty() ? "multicast" : "server " + options.discovery_server;
    extra["grant_lead"] = grant_lead;
    try {
      const SteppingStats stats = orchestrator.Step(io, extra);
      if (extra.contains("restarts")) list(orchestrator.Participants());  // the replacements
      RecordCounters(orchestrator.counters(), extra);
      return stats;
    } catch (const std::exception& error) {
      RecordCounters(orchestrator.counters(), extra);
      orchestrator.Abort(error.what());
      throw;
    }
  };
}

Stepper LocalDdsStepper(const Scenario& scenario, const DdsOptions& options,
                        std::int64_t grant_lead, std::size_t point_index) {
  return [scenario, options, grant_lead, point_index](const StepIo& io,
                                                      nlohmann::ordered_json& participants_json,
                                                      nlohmann::ordered_json& extra) {
    DdsOptions point_options = options;
    const std::string suffix = fmt::format("-p{}", point_index);
    point_options.run_id = MakeRunId().substr(0, kMaxRunIdLength - suffix.size()) + suffix;
    // A sweep point's processes are not restarted (docs/faults.md): a lost one fails the point.
    point_options.restarts = 0;
    extra["run_id"] = point_options.run_id;
    // The stop signals stay with the handlers of process/signals.h: the progress
    // callback sees them while this process steps the run as its orchestrator.
    ChildProcesses children(false);
    for (const Role role : kAllRoles) {
      children.Spawn(ParticipantExecutable(role), ParticipantArguments(role, point_options));
    }
    SteppingStats stats;
    try {
      DdsOrchestrator orchestrator(point_options, scenario, grant_lead);
      stats = DdsStepper(orchestrator, orchestrator.Join(), point_options, grant_lead)(
          io, participants_json, extra);
    } catch (...) {
      // The participants were told (abort); let them end on their own before the rest are
      // killed, so that none is left behind.
      children.WaitAll(std::nullopt, std::chrono::milliseconds(2000));
      throw;
    }
    if (const int status = children.WaitAll(std::nullopt, std::chrono::milliseconds(5000));
        status != 0) {
      throw ProtocolError(fmt::format("a participant of run {} ended with exit status {}",
                                      point_options.run_id, status));
    }
    return stats;
  };
}

}  // namespace kneecosim
