// kneecosim-orchestrator: steps one run of the left leg, right leg and crank processes over DDS
// and records trajectory.csv, run.json and the plots.
//   kneecosim-orchestrator SCENARIO [--set k=v]... --out DIR [--domain N] [--run-id ID]
//                          [--join-timeout S] [--dds-transport udp|default|shm] [--no-plots]
// Exit status: 0 ok, 1 run failure (join timeout, duplicate role, abort, lost participant),
// 2 bad input (nothing written).

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>

#include "config/scenario_loader.h"
#include "dds/discovery_server.h"
#include "dds/shm_cleanup.h"
#include "model/errors.h"
#include "orchestrator/dds_run.h"
#include "orchestrator/output.h"
#include "orchestrator/resume.h"
#include "process/dds_cli.h"
#include "process/signals.h"

namespace fs = std::filesystem;
using namespace kneecosim;

namespace {

struct Options {
  std::string scenario_file;
  std::vector<std::string> overrides;
  std::string out;
  bool out_created = false;
  DdsOptions dds;
  std::string transport = kDefaultDdsTransport;
  std::int64_t grant_lead = kDefaultGrantLead;
  bool no_plots = false;
  bool start_discovery_server = false;
  double checkpoint_interval_s = 1.0;
  bool resume = false;  ///< go on from the --out folder's checkpoint
};

int Run(Options& options) {
  // Bad input is reported before anything is created.
  const Scenario scenario = LoadScenario(options.scenario_file, options.overrides);
  if (scenario.sweep) {
    throw ConfigError(
        fmt::format("{}: is a sweep ([sweep] {}); the orchestrator runs one "
                    "scenario: run sweeps with `kneecosim run`",
                    options.scenario_file, scenario.sweep->key));
  }
  if (options.out.empty()) {
    throw ConfigError("--out \"\": an empty folder name; give a new folder");
  }
  // kneecosim run has checked the space for the folder it created.
  std::optional<CheckpointFile> checkpoint;
  if (options.resume) {
    checkpoint = ReadCheckpoint(options.out);
    if (!checkpoint) {
      throw ConfigError(fmt::format("--resume: {} has no checkpoint file", options.out));
    }
    CheckResumable(*checkpoint, scenario, options.out);
  } else if (!options.out_created) {
    CheckOutputFits(options.out, scenario.StepCount() + 1, options.scenario_file);
  }
  options.dds.transport = ParseDdsTransport(options.transport);
  options.dds.identity = "orchestrator";
  ValidateMultihostOptions(options.dds);
  if (options.start_discovery_server && options.dds.discovery_server.empty()) {
    throw ConfigError(
        "--start-discovery-server: needs --discovery-server HOST:PORT (the address to serve on)");
  }
  if (options.dds.run_id.empty()) options.dds.run_id = MakeRunId();
  ValidateRunId(options.dds.run_id);
  if (options.resume) {
    // The folder is the run's own: checked above.
  } else if (options.out_created) {
    if (!fs::is_directory(options.out) || !fs::is_empty(options.out)) {
      throw ConfigError(fmt::format("--out {} --out-created: not an empty folder", options.out));
    }
  } else if (fs::exists(options.out)) {
    throw ConfigError(
        fmt::format("--out {}: the folder already exists; kneecosim never writes "
                    "over an earlier run: choose a new folder",
                    options.out));
  }

  const auto created = std::chrono::steady_clock::now();
  // Before the orchestrator's own participant, which is one of its clients.
  std::unique_ptr<DiscoveryServer> discovery_server;
  if (options.start_discovery_server) {
    discovery_server = std::make_unique<DiscoveryServer>(
        ParseDiscoveryServer(options.dds.discovery_server), options.dds);
  }
  DdsOrchestrator orchestrator(options.dds, scenario, options.grant_lead);
  // Ended before the orchestrator it refers to is destroyed.
  const StopSubscription stop([&orchestrator](int signal) {
    orchestrator.RequestStop(fmt::format("kneecosim-orchestrator: interrupted by SIG{} ({})",
                                         sigabbrev_np(signal), strsignal(signal)));
  });
  const bool say = !options.dds.quiet;
  if (say) {
    fmt::print(
        "kneecosim-orchestrator: run {} ({}) on DDS domain {} ({}): waiting for left_leg, "
        "right_leg, crank\n",
        options.dds.run_id, scenario.name, options.dds.domain_id, options.transport);
  }
  std::fflush(stdout);
  const std::vector<JoinedParticipant> joined = orchestrator.Join(options.resume);
  for (const JoinedParticipant& p : joined) {
    if (!say) break;
    const std::vector<std::string> addresses = orchestrator.Addresses(p);
    fmt::print("kneecosim-orchestrator: {} joined from {} pid {}{}\n", RoleName(p.role), p.host,
               p.pid, addresses.empty() ? "" : fmt::format(" ({})", fmt::join(addresses, ", ")));
  }
  // Discovery, handshake and matching of every endpoint (docs/multihost.md quotes these).
  if (say) {
    fmt::print(
        "kneecosim-orchestrator: all joined and matched {:.3f} s after the orchestrator's "
        "participant was created\n",
        std::chrono::duration<double>(std::chrono::steady_clock::now() - created).count());
  }
  std::fflush(stdout);

  const fs::path folder = options.out_created || options.resume
                              ? fs::path(options.out)
                              : CreateOutputFolder(options.out, scenario.name);
  RunDescription description;
  description.scenario = scenario;
  description.scenario_file = options.scenario_file;
  description.overrides = options.overrides;
  description.mode = RunMode::kCosim;
  description.transport = RunTransport::kDds;
  description.run_id = options.dds.run_id;
  description.make_plots = !options.no_plots;
  description.build_id = BuildId();
  description.checkpoint_interval_s = options.checkpoint_interval_s;
  description.paths_only = options.dds.quiet;
  description.show_progress = say;
  description.dds = {{"domain", options.dds.domain_id},
                     {"dds_transport", options.transport},
                     {"security", options.dds.security_dir},
                     {"discovery_server", options.dds.discovery_server}};
  if (checkpoint) {
    description.resume = &*checkpoint;
    if (say)
      fmt::print("kneecosim-orchestrator: resuming from step {} (checkpoint of run {}, {})\n",
                 checkpoint->checkpoint.point.step, checkpoint->run_id, checkpoint->written_at);
  }
  const RecordedRun run = RecordRun(
      description, folder, DdsStepper(orchestrator, joined, options.dds, options.grant_lead));
  return run.completed ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a pipe (| tee) sees every line as it is printed
  CLI::App app{
      "kneecosim-orchestrator: steps one run of kneecosim-left-leg, kneecosim-right-leg and "
      "kneecosim-crank over DDS and records trajectory.csv, run.json and the plots"};
  Options options;
  app.set_version_flag("--version", "kneecosim-orchestrator " + BuildId(),
                       "Print the build id (what participants of one run must share) and exit");
  app.add_option("scenario", options.scenario_file, "Scenario TOML file")->required();
  app.add_option("--set", options.overrides, "Override a scenario key, table.key=value")
      ->allow_extra_args(false);
  app.add_option("--out", options.out, "Output folder (must not exist)")->required();
  app.add_flag("--out-created", options.out_created,
               "The --out folder was created empty for this run (by kneecosim run)")
      ->group("");
  app.add_option("--domain", options.dds.domain_id, "DDS domain id")->check(WholeNumberIn(0, 232));
  app.add_option("--run-id", options.dds.run_id, "Run id (default: host-pid-time)");
  app.add_option("--join-timeout", options.dds.join_timeout_s,
                 "Seconds to wait for the three participants")
      ->check(NumberAbove(0));
  app.add_option("--step-timeout", options.dds.step_timeout_s,
                 "Seconds without a new trajectory row before the run is aborted")
      ->check(NumberAbove(0));
  app.add_option("--dds-transport", options.transport, kDdsTransportHelp)
      ->check(OneOf(DdsTransportChoices()));
  app.add_option("--grant-lead", options.grant_lead, "Steps granted ahead of the last complete row")
      ->check(WholeNumberIn(1, 100000));
  app.add_flag("--no-plots", options.no_plots, "Skip the PNG plots");
  app.add_option("--restarts", options.dds.restarts,
                 "Participants lost during the run that may be replaced (by kneecosim run, or a "
                 "process started by hand); every participant then rolls back to the last "
                 "checkpoint. 0: a lost participant aborts the run")
      ->check(WholeNumberIn(0, 1000));
  app.add_option("--rejoin-timeout", options.dds.rejoin_timeout_s,
                 "Seconds to wait for a lost participant's replacement before aborting")
      ->check(NumberAbove(0));
  app.add_option("--checkpoint-interval", options.checkpoint_interval_s,
                 "Seconds between writes of the checkpoint file (0: at every restart point)")
      ->check(NumberAbove(0, true));
  app.add_flag("--resume", options.resume,
               "Go on from the checkpoint in the --out folder (kneecosim resume does this)")
      ->group("");
  app.add_option("--pace", options.dds.pace,
                 "At most this many simulated seconds per wall second (1: real time): the grants "
                 "are paced; the bytes do not change. Default: as fast as it goes")
      ->check(NumberAbove(0));
  app.add_flag(
      "--quiet", options.dds.quiet,
      "Print only errors and, at the end, the paths of the outputs (kneecosim run --quiet)");
  AddMultihostOptions(app, options.dds);
  app.add_flag("--start-discovery-server", options.start_discovery_server,
               "Serve as the Discovery Server (in this process) on the --discovery-server "
               "address, with discovery periods tuned to 50 ms");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    return ReportParseError(app, error, "kneecosim-orchestrator");
  }
  try {
    CleanStaleSharedMemory();  // what killed processes left behind (dds/shm_cleanup.h)
    struct CleanupAtExit {
      ~CleanupAtExit() { CleanStaleSharedMemory(); }
    } cleanup_at_exit;
    // A second signal too must reach the orchestrator: it tells the participants first.
    InstallStopSignalHandlers(SecondStopSignal::kDelivered);
    return Run(options);
  } catch (const ConfigError& error) {
    fmt::print(stderr, "kneecosim-orchestrator: {}\n", error.what());
    return 2;
  } catch (const std::exception& error) {
    fmt::print(stderr, "kneecosim-orchestrator: {}\n", error.what());
    return 1;
  }
}
