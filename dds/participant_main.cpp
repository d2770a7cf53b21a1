#include "dds/participant_main.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstring>

#include "dds/signal_watcher.h"
#include "model/errors.h"

namespace kneecosim {

namespace {

/// Clears the signal handler before the node it refers to is destroyed.
struct HandlerReset {
  SignalWatcher& watcher;
  ~HandlerReset() { watcher.SetHandler({}); }
};

}  // namespace

int ParticipantMain(Role role, int argc, char** argv, const ParticipantFactory& factory) {
  const std::string program = "kneecosim-" + RoleName(role);
  std::string program_dashed = program;
  std::replace(program_dashed.begin(), program_dashed.end(), '_', '-');
  CLI::App app{fmt::format(
      "{}: the {} of a kneecosim co-simulation over DDS. Announces itself, receives the run "
      "configuration from kneecosim-orchestrator, steps when granted, exits 0 when the run ends.",
      program_dashed, RoleName(role))};
  DdsOptions options;
  options.join_timeout_s = 30.0;
  std::string transport = "default";
  app.add_option("--domain", options.domain_id, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--run-id", options.run_id,
                 "Join only the run with this id (default: the run of whichever orchestrator "
                 "answers first)");
  app.add_option("--dds-transport", transport,
                 "default: Fast DDS defaults; shm: shared memory only; udp: UDPv4 only")
      ->check(CLI::IsMember({"default", "shm", "udp"}));
  app.add_option("--join-timeout", options.join_timeout_s,
                 "Seconds to wait for an orchestrator to acknowledge, configure and start the run")
      ->check(CLI::PositiveNumber);
  app.add_option("--step-timeout", options.step_timeout_s,
                 "Seconds to wait for the inputs of one step")
      ->check(CLI::PositiveNumber);
  try {
    app.parse(argc, argv);
    options.transport = ParseDdsTransport(transport);
    if (!options.run_id.empty()) ValidateRunId(options.run_id);
  } catch (const CLI::ParseError& error) {
    const int status = app.exit(error);
    return status == 0 ? 0 : 2;
  } catch (const ConfigError& error) {
    fmt::print(stderr, "{}: {}\n", program_dashed, error.what());
    return 2;
  }

  try {
    SignalWatcher watcher;  // before the DDS threads exist
    DdsParticipantNode node(role, options);
    HandlerReset reset{watcher};
    watcher.SetHandler([&node, &program_dashed](int signal) {
      node.RequestStop(fmt::format("{}: interrupted by {}", program_dashed, strsignal(signal)));
    });
    const ParticipantRunSummary summary = node.Run(factory);
    fmt::print("{}: run {} done: {} steps{}\n", program_dashed, summary.run_id, summary.steps,
               summary.foreign_samples > 0
                   ? fmt::format(" ({} samples of other runs ignored)", summary.foreign_samples)
                   : "");
    return 0;
  } catch (const ConfigError& error) {
    fmt::print(stderr, "{}: {}\n", program_dashed, error.what());
    return 2;
  } catch (const std::exception& error) {
    fmt::print(stderr, "{}: {}\n", program_dashed, error.what());
    return 1;
  }
}

}  // namespace kneecosim
