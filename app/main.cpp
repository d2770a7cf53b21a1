// kneecosim: the front door. `kneecosim run SCENARIO ...` runs a scenario (co-simulation over
// DDS or in one process, or the monolithic reference); `kneecosim figures` draws the paper's
// analytic figures.

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "app/analytic_figures.h"
#include "app/animate_command.h"
#include "app/dashboard_command.h"
#include "app/inspect_commands.h"
#include "app/security_command.h"
#include "config/scenario_loader.h"
#include "dds/dds_cli.h"
#include "dds/dds_options.h"
#include "dds/discovery_server.h"
#include "model/errors.h"
#include "orchestrator/dds_run.h"
#include "orchestrator/launcher.h"
#include "orchestrator/output.h"
#include "orchestrator/resume.h"
#include "orchestrator/run_recorder.h"
#include "orchestrator/stop_signals.h"
#include "orchestrator/sweep.h"

namespace fs = std::filesystem;
using namespace kneecosim;

namespace {

int DefaultJobs() { return std::max(1, static_cast<int>(std::thread::hardware_concurrency())); }

struct RunOptions {
  std::string scenario_file;
  std::vector<std::string> overrides;
  std::string out;
  bool out_given = false;  ///< --out was on the command line (even as "")
  std::string transport = "dds";
  std::string mode = "cosim";
  int domain = 0;
  std::string dds_transport = kDefaultDdsTransport;
  std::string run_id;
  double join_timeout_s = 10.0;
  bool no_plots = false;
  double pace = 0.0;  ///< simulated seconds per wall second; 0: as fast as it goes
  std::string security_dir;
  std::string discovery_server;  ///< HOST:PORT, or "auto"
  int jobs = DefaultJobs();      ///< sweep points run at the same time
  int restarts = 3;              ///< DDS: lost participants replaced (docs/faults.md)
  double rejoin_timeout_s = 10.0;
  double checkpoint_interval_s = 1.0;
};

int Run(const RunOptions& options) {
  // Ctrl-C, SIGTERM, SIGHUP: an in-process run stops at its next progress report and ends as an
  // aborted run (run.json, partial trajectory, exit 1); a DDS run forwards them (launcher.h).
  // Only `run`: the other commands keep the default actions (the watch commands their own).
  InstallStopSignalHandlers();
  // Everything is validated before anything is created.
  if (options.out_given && options.out.empty()) {
    throw ConfigError(
        "--out \"\": an empty folder name; give a new folder, or leave --out away for "
        "runs/<scenario>-<time>");
  }
  const Scenario scenario = LoadScenario(options.scenario_file, options.overrides);
  const std::size_t points = scenario.sweep ? scenario.sweep->values.size() : 1;
  CheckOutputFits(options.out, static_cast<std::int64_t>(points) * (scenario.StepCount() + 1),
                  options.scenario_file);
  if (ScenarioFileSetsNoKey(options.scenario_file)) {
    fmt::print(stderr,
               "kneecosim: {} sets no key: every default applies (the paper's scenario{})\n",
               options.scenario_file, options.overrides.empty() ? "" : " with the --set overrides");
  }
  const bool dds = options.mode == "cosim" && options.transport == "dds";
  DdsOptions dds_options;
  dds_options.domain_id = options.domain;
  dds_options.transport = ParseDdsTransport(options.dds_transport);
  dds_options.join_timeout_s = options.join_timeout_s;
  dds_options.pace = options.pace;
  dds_options.restarts = options.restarts;
  dds_options.rejoin_timeout_s = options.rejoin_timeout_s;
  if (!options.run_id.empty()) ValidateRunId(options.run_id);
  dds_options.run_id = options.run_id.empty() ? MakeRunId() : options.run_id;
  // Multi-host options (docs/multihost.md): the four processes need every
  // certificate here.
  dds_options.security_dir = options.security_dir;
  const bool auto_discovery_server = options.discovery_server == "auto";
  dds_options.discovery_server =
      auto_discovery_server
          ? fmt::format("127.0.0.1:{}", kAutoDiscoveryServerBasePort + options.domain)
          : options.discovery_server;
  for (const std::string identity : {"left_leg", "right_leg", "crank", "orchestrator"}) {
    dds_options.identity = identity;
    ValidateMultihostOptions(dds_options);
  }
  dds_options.identity = "orchestrator";  // the in-process orchestrator of a DDS sweep
  std::unique_ptr<DiscoveryServer> discovery_server;
  if (auto_discovery_server && dds) {
    DdsOptions server_options = dds_options;
    server_options.identity = "observer";  // a server publishes no kneecosim topic
    discovery_server = std::make_unique<DiscoveryServer>(
        ParseDiscoveryServer(dds_options.discovery_server), server_options);
  }
  RunDescription description;
  description.scenario = scenario;
  description.scenario_file = options.scenario_file;
  description.overrides = options.overrides;
  description.mode = options.mode;
  description.transport = options.mode == "cosim" ? options.transport : "none";
  description.make_plots = !options.no_plots;
  description.build_id = BuildId();
  description.checkpoint_interval_s = options.checkpoint_interval_s;
  const auto make_stepper = [&](const Scenario& point, std::size_t point_index) {
    if (options.mode == "monolithic") return MonolithicStepper(point);
    if (options.mode == "reference") return ReferenceStepper(point);
    if (dds) return LocalDdsStepper(point, dds_options, kDefaultGrantLead, point_index);
    return InProcessStepper(point, options.pace);
  };
  const fs::path folder = CreateOutputFolder(options.out, scenario.name);
  if (scenario.sweep) return RunSweep(description, folder, make_stepper, options.jobs) ? 0 : 1;
  if (dds) {
    // Four processes: the orchestrator records into `folder`, the participants join it.
    DdsLaunch launch;
    launch.scenario_file = options.scenario_file;
    launch.overrides = options.overrides;
    launch.out_folder = folder;
    launch.options = dds_options;
    launch.no_plots = options.no_plots;
    launch.checkpoint_interval_s = options.checkpoint_interval_s;
    const int status = LaunchDdsRun(launch);
    std::error_code ignored;
    if (fs::is_empty(folder, ignored)) fs::remove(folder, ignored);  // the run never started
    return status;
  }
  return RecordRun(description, folder, make_stepper(scenario, 0)).completed ? 0 : 1;
}

/// --restarts, --rejoin-timeout and --checkpoint-interval, the same on `run` and `resume`.
void AddRestartOptions(CLI::App& command, int& restarts, double& rejoin_timeout_s,
                       double& checkpoint_interval_s) {
  command
      .add_option("--restarts", restarts,
                  "DDS: participant processes that die (kill -9, a crash) are started again, this "
                  "many times per run, and every participant rolls back to the last checkpoint "
                  "(docs/faults.md); 0: a lost participant aborts the run")
      ->check(WholeNumberIn(0, 1000));
  command
      .add_option("--rejoin-timeout", rejoin_timeout_s,
                  "DDS: seconds the orchestrator waits for a lost participant's replacement")
      ->check(NumberAbove(0));
  command
      .add_option("--checkpoint-interval", checkpoint_interval_s,
                  "Seconds between writes of the run folder's checkpoint file, which `kneecosim "
                  "resume` goes on from (0: at every restart point, cosim.checkpoint_every)")
      ->check(NumberAbove(0, true));
}

/// Steps to turn `a` into `b` (insert, delete, replace one character): for "did you mean".
std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

/// The first argument when it is not an option: `help [COMMAND]` prints help (exit 0), an unknown
/// command is refused naming the valid ones (exit 2). Returns the exit status, or -1 to go on.
int HandleCommandWord(CLI::App& app, int argc, char** argv) {
  std::vector<std::string> names;
  for (const CLI::App* command : app.get_subcommands({})) names.push_back(command->get_name());
  if (argc < 2) {
    fmt::print(stderr, "kneecosim: a command is required: {} (kneecosim help)\n",
               fmt::join(names, ", "));
    return 2;
  }
  if (argv[1][0] == '-') return -1;
  const std::string word = argv[1];
  if (std::find(names.begin(), names.end(), word) != names.end()) return -1;
  if (word == "help") {
    if (argc >= 3) {
      for (CLI::App* command : app.get_subcommands({})) {
        if (command->get_name() == argv[2]) {
          fmt::print("{}", command->help());
          return 0;
        }
      }
    }
    fmt::print("{}", app.help());
    return 0;
  }
  std::string closest;
  std::size_t best = 3;  // suggest only a near miss
  for (const std::string& name : names) {
    const std::size_t distance = EditDistance(word, name);
    if (distance < best) {
      best = distance;
      closest = name;
    }
  }
  fmt::print(stderr, "kneecosim: unknown command '{}'; commands: {}{} (kneecosim help)\n", word,
             fmt::join(names, ", "), closest.empty() ? "" : "; did you mean " + closest + "?");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  // A pipe (| tee) sees every line as it is printed, not at the end.
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  CLI::App app{
      "kneecosim: distributed co-simulation of the knee extension-flexion cycle in "
      "bicycle riding (left leg, right leg and crank over Fast DDS)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "kneecosim " + BuildId(),
                       "Print the build id (what participants of one run must share) and exit");
  std::function<int()> security_action;
  AddSecurityCommand(app, security_action);
  std::function<int()> inspect_action;
  AddInspectCommands(app, inspect_action);
  std::function<int()> animate_action;
  AddAnimateCommand(app, animate_action);
  std::function<int()> dashboard_action;
  AddDashboardCommand(app, dashboard_action);

  RunOptions run_options;
  CLI::App* run =
      app.add_subcommand("run", "Run a scenario and write trajectory.csv, run.json and plots");
  run->add_option("scenario", run_options.scenario_file,
                  "Scenario TOML file, e.g. scenarios/paper.toml")
      ->required();
  run->add_option("--set", run_options.overrides,
                  "Override a scenario key, table.key=value (repeatable), e.g. --set model.x=4")
      ->allow_extra_args(false);
  CLI::Option* run_out = run->add_option(
      "--out", run_options.out,
      "Output folder (must not exist); default: a new folder runs/<scenario>-<time>");
  run->add_option("--transport", run_options.transport,
                  "dds: orchestrator, left leg, right leg and crank as four processes over Fast "
                  "DDS (default); inproc: all participants in this process")
      ->check(CLI::IsMember({"dds", "inproc"}));
  run->add_option("--mode", run_options.mode,
                  "cosim: the three participants co-simulated; monolithic: one CVODE solve of "
                  "the whole system at cosim.rtol/atol; reference: the whole system with an "
                  "8th-order Runge-Kutta at rtol 1e-13, atol 1e-15 (slow: what errors are "
                  "measured against)")
      ->check(CLI::IsMember({"cosim", "monolithic", "reference"}));
  run->add_option("--domain", run_options.domain, "DDS domain id")->check(WholeNumberIn(0, 232));
  run->add_option("--dds-transport", run_options.dds_transport, kDdsTransportHelp)
      ->check(CLI::IsMember(DdsTransportChoices()));
  run->add_option("--run-id", run_options.run_id, "DDS run id (default: host-pid-time)");
  run->add_option("--join-timeout", run_options.join_timeout_s,
                  "Seconds the orchestrator waits for the three participants")
      ->check(NumberAbove(0));
  run->add_flag("--no-plots", run_options.no_plots, "Skip the PNG plots");
  run->add_option("--pace", run_options.pace,
                  "At most this many simulated seconds per wall second (1: real time), e.g. to "
                  "watch a run; the bytes do not change. Default: as fast as it goes")
      ->check(CLI::PositiveNumber);
  run->add_option("--jobs", run_options.jobs,
                  "Sweep points run at the same time (default: the number of cores, here " +
                      std::to_string(DefaultJobs()) + "); the outputs are the same for every N")
      ->check(CLI::Range(1, 1024));
  run->add_option("--security", run_options.security_dir,
                  "DDS Security folder from `kneecosim security init DIR`: every process "
                  "authenticates with its role's certificate; topics access-controlled, encrypted");
  run->add_option("--discovery-server", run_options.discovery_server,
                  "HOST:PORT of a Fast DDS Discovery Server (server id 0) instead of multicast "
                  "discovery; `auto`: start one in this process on 127.0.0.1:" +
                      std::to_string(kAutoDiscoveryServerBasePort) + "+domain");
  AddRestartOptions(*run, run_options.restarts, run_options.rejoin_timeout_s,
                    run_options.checkpoint_interval_s);

  ResumeOptions resume_options;
  CLI::App* resume = app.add_subcommand(
      "resume",
      "Go on with a run whose processes died (orchestrator killed, Ctrl-C, power cut) from its "
      "folder's checkpoint, in-process or over DDS as it ran: the same bytes as a run that "
      "never stopped");
  resume->add_option("run_dir", resume_options.folder, "The run's output folder")->required();
  resume->add_option("--domain", resume_options.domain, "DDS domain id (default: the run's)")
      ->check(WholeNumberIn(0, 232));
  resume
      ->add_option("--join-timeout", resume_options.join_timeout_s,
                   "Seconds the orchestrator waits for the three participants")
      ->check(NumberAbove(0));
  AddRestartOptions(*resume, resume_options.restarts, resume_options.rejoin_timeout_s,
                    resume_options.checkpoint_interval_s);
  resume
      ->add_option("--pace", resume_options.pace,
                   "At most this many simulated seconds per wall second")
      ->check(CLI::PositiveNumber);
  resume->add_flag("--no-plots", resume_options.no_plots, "Skip the PNG plots");

  std::string figures_out;
  double figures_t_end = 10.0, figures_x_max = 10.0;
  int figures_points = 121;
  CLI::App* figures = app.add_subcommand(
      "figures", "Draw the paper's analytic Figs. 2-4 (kink, soliton, kink-soliton)");
  figures->add_option("--out", figures_out, "Output folder (must not exist)")->required();
  figures->add_option("--t-end", figures_t_end, "Time span in s")->check(NumberAbove(0));
  figures->add_option("--x-max", figures_x_max, "Muscle length change span")->check(NumberAbove(0));
  figures->add_option("--points", figures_points, "Grid points per axis")
      ->check(WholeNumberIn(2, 1000));

  if (const int status = HandleCommandWord(app, argc, argv); status >= 0) return status;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    if (error.get_exit_code() == 0) return app.exit(error);  // --help, --version
    fmt::print(stderr, "kneecosim: {} (see kneecosim --help)\n", error.what());
    return 2;
  }
  run_options.out_given = run_out->count() > 0;
  try {
    if (security_action) return security_action();
    if (inspect_action) return inspect_action();
    if (animate_action) return animate_action();
    if (dashboard_action) return dashboard_action();
    if (run->parsed()) return Run(run_options);
    if (resume->parsed()) {
      InstallStopSignalHandlers();
      return ResumeRun(resume_options);
    }
    if (figures->parsed()) {
      if (figures_out.empty())
        throw ConfigError("--out \"\": an empty folder name; give a new folder");
      const fs::path folder = CreateOutputFolder(figures_out, "figures");
      const bool plotted = WriteAnalyticFigures(model::TorqueDriveParams{}, folder, figures_t_end,
                                                figures_x_max, figures_points);
      fmt::print("figures: {}\n", folder.string());
      return plotted ? 0 : 1;
    }
  } catch (const ConfigError& error) {
    fmt::print(stderr, "kneecosim: {}\n", error.what());
    return 2;
  } catch (const std::exception& error) {
    fmt::print(stderr, "kneecosim: {}\n", error.what());
    return 1;
  }
  return 0;
}
