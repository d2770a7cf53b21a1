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
#include "app/scenarios_command.h"
#include "app/security_command.h"
#include "config/scenario_loader.h"
#include "dds/dds_options.h"
#include "dds/discovery_server.h"
#include "model/errors.h"
#include "orchestrator/dds_run.h"
#include "orchestrator/launcher.h"
#include "orchestrator/output.h"
#include "orchestrator/resume.h"
#include "orchestrator/run_recorder.h"
#include "orchestrator/sweep.h"
#include "process/dds_cli.h"
#include "process/signals.h"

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
  bool quiet = false;              ///< only errors and the paths of the outputs
  std::vector<std::string> given;  ///< the options on the command line (--domain, ...)
};

bool Given(const RunOptions& options, const std::string& option) {
  return std::find(options.given.begin(), options.given.end(), option) != options.given.end();
}

/// Options that mean nothing for this kind of run are refused (one line, exit 2) rather than
/// silently ignored: the DDS options without DDS, --jobs without a sweep, --pace and the
/// checkpoints without co-simulation, the co-simulation scheme's keys with --mode monolithic or
/// reference. --domain and --dds-transport without DDS (harmless, and passed by scripts to every
/// run) are said once to be ignored.
void RefuseIgnoredOptions(const RunOptions& options, const Scenario& scenario) {
  // --mode monolithic and --mode reference: one solve of the whole system in this process.
  const RunMode run_mode = ParseRunMode(options.mode, "--mode");
  const RunTransport transport = ParseRunTransport(options.transport, "--transport");
  const bool monolithic = run_mode != RunMode::kCosim;
  const bool dds = TransportOf(run_mode, transport) == RunTransport::kDds;
  const std::string mode = "--mode " + options.mode;
  const std::string kind =
      monolithic ? mode + " (one solve in this process)" : std::string("--transport inproc");
  if (monolithic && Given(options, "--transport") && transport == RunTransport::kDds) {
    throw ConfigError(fmt::format(
        "--transport dds: {} is one solve in this process; leave --transport away, or use "
        "--mode cosim",
        mode));
  }
  if (!dds) {
    // Where the DDS domain and transport are (scripts pass them to every run): said once.
    std::vector<std::string> ignored;
    for (const char* option : {"--domain", "--dds-transport"}) {
      if (Given(options, option)) ignored.push_back(option);
    }
    if (!ignored.empty()) {
      fmt::print(stderr, "kneecosim: note: {} ignored: this run is {}\n", fmt::join(ignored, ", "),
                 kind);
    }
    // Options whose effect the user counts on (security, restarts, ...): refused.
    for (const char* option : {"--run-id", "--join-timeout", "--security", "--discovery-server",
                               "--restarts", "--rejoin-timeout"}) {
      if (Given(options, option)) {
        throw ConfigError(
            fmt::format("{}: a DDS option, but this run is {}: leave it away, or run over DDS "
                        "(--transport dds, --mode cosim)",
                        option, kind));
      }
    }
  }
  if (Given(options, "--jobs") && !scenario.sweep) {
    throw ConfigError(fmt::format(
        "--jobs {}: runs the points of a sweep at the same time, and {} is one run, not a "
        "sweep: leave it away",
        options.jobs, options.scenario_file));
  }
  if (monolithic) {
    for (const char* option : {"--pace", "--checkpoint-interval"}) {
      if (Given(options, option)) {
        throw ConfigError(
            fmt::format("{}: co-simulation only; {} is one solve: leave it away", option, mode));
      }
    }
    for (const std::string& assignment : options.overrides) {
      for (const char* key :
           {"cosim.scheme", "cosim.window", "cosim.tolerance", "cosim.max_iterations",
            "cosim.extrapolation", "cosim.checkpoint_every"}) {
        if (assignment.rfind(std::string(key), 0) == 0 &&
            assignment.find('=') == std::string(key).size()) {
          throw ConfigError(fmt::format(
              "--set {}: a key of the co-simulation scheme, and {} uses none: leave it away, "
              "or use --mode cosim",
              assignment, mode));
        }
      }
    }
  }
}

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
  RefuseIgnoredOptions(options, scenario);
  const std::size_t points = scenario.sweep ? scenario.sweep->values.size() : 1;
  CheckOutputFits(options.out, static_cast<std::int64_t>(points) * (scenario.StepCount() + 1),
                  options.scenario_file);
  if (ScenarioFileSetsNoKey(options.scenario_file)) {
    fmt::print(stderr,
               "kneecosim: {} sets no key: every default applies (the paper's scenario{})\n",
               options.scenario_file, options.overrides.empty() ? "" : " with the --set overrides");
  }
  const RunMode mode = ParseRunMode(options.mode, "--mode");
  const RunTransport transport =
      TransportOf(mode, ParseRunTransport(options.transport, "--transport"));
  const bool dds = transport == RunTransport::kDds;
  DdsOptions dds_options;
  dds_options.domain_id = options.domain;
  dds_options.transport = ParseDdsTransport(options.dds_transport);
  dds_options.join_timeout_s = options.join_timeout_s;
  dds_options.pace = options.pace;
  dds_options.restarts = options.restarts;
  dds_options.rejoin_timeout_s = options.rejoin_timeout_s;
  dds_options.quiet = options.quiet;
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
  description.mode = mode;
  description.transport = transport;
  description.make_plots = !options.no_plots;
  description.build_id = BuildId();
  description.checkpoint_interval_s = options.checkpoint_interval_s;
  description.paths_only = options.quiet;
  description.show_progress = !options.quiet;
  const auto make_stepper = [&](const Scenario& point, std::size_t point_index) {
    switch (mode) {
      case RunMode::kMonolithic:
        return MonolithicStepper(point);
      case RunMode::kReference:
        return ReferenceStepper(point);
      case RunMode::kCosim:
        break;
    }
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

/// "kneecosim security init": the command's words from the program name on.
std::string CommandPath(const CLI::App* command) {
  std::string path = command->get_name();
  for (const CLI::App* parent = command->get_parent(); parent != nullptr;
       parent = parent->get_parent()) {
    path = parent->get_name() + " " + path;
  }
  return path;
}

/// "kneecosim security: a command is required: init" for a command that needs one.
std::string SubcommandList(const CLI::App& command) {
  std::vector<std::string> names;
  for (const CLI::App* sub : const_cast<CLI::App&>(command).get_subcommands({})) {
    names.push_back(sub->get_name());
  }
  return fmt::format("{}", fmt::join(names, ", "));
}

/// The command found by `help WORD...` (`help security init`), or null naming what is unknown.
CLI::App* FindCommand(CLI::App& app, int argc, char** argv, int first, std::string& unknown) {
  CLI::App* command = &app;
  for (int i = first; i < argc; ++i) {
    CLI::App* found = nullptr;
    for (CLI::App* sub : command->get_subcommands({})) {
      if (sub->get_name() == argv[i]) found = sub;
    }
    if (found == nullptr) {
      unknown = argv[i];
      return command;
    }
    command = found;
  }
  return command;
}

/// The first argument when it is not an option: `help [COMMAND...]` prints help (exit 0; an
/// unknown command exit 2), an unknown command is refused naming the valid ones (exit 2).
/// Returns the exit status, or -1 to go on.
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
  if (word == "help") {
    std::string unknown;
    CLI::App* command = FindCommand(app, argc, argv, 2, unknown);
    if (!unknown.empty()) {
      const std::string path = CommandPath(command);
      fmt::print(stderr, "kneecosim help: unknown command '{}'; commands of {}: {}\n", unknown,
                 path, SubcommandList(*command));
      return 2;
    }
    fmt::print("{}", command->get_parent() == nullptr
                         ? command->help()
                         : command->help(CommandPath(command->get_parent())));
    return 0;
  }
  if (std::find(names.begin(), names.end(), word) != names.end()) return -1;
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

/// CLI11's parse errors in the project's form: one line, "what: what is wrong; what is valid".
std::string DescribeParseError(CLI::App& app, const CLI::ParseError& error) {
  CLI::App* command = &app;
  while (!command->get_subcommands().empty()) command = command->get_subcommands().front();
  const std::string name = CommandPath(command);
  const std::string text = error.what();
  if (dynamic_cast<const CLI::RequiredError*>(&error) != nullptr &&
      text.find("subcommand") != std::string::npos) {
    return fmt::format("{}: a command is required: {} (kneecosim help {})", name,
                       SubcommandList(*command), command->get_name());
  }
  if (dynamic_cast<const CLI::ExtrasError*>(&error) != nullptr) {
    const auto colon = text.find(": ");
    return fmt::format("{}: unexpected argument(s) {}; see kneecosim help{}", name,
                       colon == std::string::npos ? text : text.substr(colon + 2),
                       command == &app ? "" : " " + command->get_name());
  }
  if (dynamic_cast<const CLI::ArgumentMismatch*>(&error) != nullptr &&
      text.find("missing") != std::string::npos) {
    return fmt::format("{}: {}: needs a value (kneecosim help{})", name,
                       text.substr(0, text.find(": ")),
                       command == &app ? "" : " " + command->get_name());
  }
  return fmt::format("{}: {} (kneecosim help{})", name, DescribeOptionError(error),
                     command == &app ? "" : " " + command->get_name());
}

/// The options given on the command line of `command` (long names).
std::vector<std::string> GivenOptions(const CLI::App& command) {
  std::vector<std::string> given;
  for (const CLI::Option* option : command.get_options()) {
    if (option->count() > 0 && !option->get_lnames().empty()) {
      given.push_back("--" + option->get_lnames().front());
    }
  }
  return given;
}

}  // namespace

int main(int argc, char** argv) {
  // A pipe (| tee) sees every line as it is printed, not at the end.
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  CLI::App app{
      "kneecosim: distributed co-simulation of the knee extension-flexion cycle in "
      "bicycle riding (left leg, right leg and crank over Fast DDS)",
      "kneecosim"};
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
      ->check(OneOf(
          {RunTransportName(RunTransport::kDds), RunTransportName(RunTransport::kInProcess)}));
  run->add_option("--mode", run_options.mode,
                  "cosim: the three participants co-simulated; monolithic: one CVODE solve of "
                  "the whole system at cosim.rtol/atol; reference: the whole system with an "
                  "8th-order Runge-Kutta at rtol 1e-13, atol 1e-15 (slow: what errors are "
                  "measured against)")
      ->check(OneOf({RunModeName(RunMode::kCosim), RunModeName(RunMode::kMonolithic),
                     RunModeName(RunMode::kReference)}));
  run->add_option("--domain", run_options.domain, "DDS domain id")->check(WholeNumberIn(0, 232));
  run->add_option("--dds-transport", run_options.dds_transport, kDdsTransportHelp)
      ->check(OneOf(DdsTransportChoices()));
  run->add_option("--run-id", run_options.run_id, "DDS run id (default: host-pid-time)");
  run->add_option("--join-timeout", run_options.join_timeout_s,
                  "Seconds the orchestrator waits for the three participants")
      ->check(NumberAbove(0));
  run->add_flag("--no-plots", run_options.no_plots, "Skip the PNG plots");
  run->add_option("--pace", run_options.pace,
                  "At most this many simulated seconds per wall second (1: real time), e.g. to "
                  "watch a run; the bytes do not change. Default: as fast as it goes")
      ->check(NumberAbove(0));
  run->add_option("--jobs", run_options.jobs,
                  "Sweep points run at the same time (default: the number of cores, here " +
                      std::to_string(DefaultJobs()) + "); the outputs are the same for every N")
      ->check(WholeNumberIn(1, 1024));
  run->add_option("--security", run_options.security_dir,
                  "DDS Security folder from `kneecosim security init DIR`: every process "
                  "authenticates with its role's certificate; topics access-controlled, encrypted");
  run->add_option("--discovery-server", run_options.discovery_server,
                  "HOST:PORT of a Fast DDS Discovery Server (server id 0) instead of multicast "
                  "discovery; `auto`: start one in this process on 127.0.0.1:" +
                      std::to_string(kAutoDiscoveryServerBasePort) + "+domain");
  AddRestartOptions(*run, run_options.restarts, run_options.rejoin_timeout_s,
                    run_options.checkpoint_interval_s);
  run->add_flag("--quiet,-q", run_options.quiet,
                "Print only errors and, at the end, the paths of the outputs (no progress, no "
                "summary, no participant lines)");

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
      ->check(NumberAbove(0));
  resume->add_flag("--no-plots", resume_options.no_plots, "Skip the PNG plots");
  // A resumed run keeps its scenario (the checkpoint's hash): --set is refused with what works.
  std::vector<std::string> resume_overrides;
  resume->add_option("--set", resume_overrides)->group("")->allow_extra_args(false);

  std::string figures_out;
  double figures_t_end = 10.0, figures_x_max = 10.0;
  int figures_points = 121;
  CLI::App* figures = app.add_subcommand(
      "figures", "Draw the paper's analytic Figs. 2-4 (kink, soliton, kink-soliton)");
  figures->add_option("--out", figures_out, "Output folder (must not exist)")->required();
  // Bounded: the grid's t and x must stay finite numbers a plot can draw.
  figures->add_option("--t-end", figures_t_end, "Time span in s (up to 1e4)")
      ->check(NumberAbove(0, false, 1e4));
  figures->add_option("--x-max", figures_x_max, "Muscle length change span (up to 1e4)")
      ->check(NumberAbove(0, false, 1e4));
  figures->add_option("--points", figures_points, "Grid points per axis")
      ->check(WholeNumberIn(2, 1000));

  std::string scenarios_dir = ShippedScenariosFolder().string();
  CLI::App* scenarios = app.add_subcommand(
      "scenarios", "List the shipped scenarios with their descriptions and main keys");
  scenarios->add_option("dir", scenarios_dir,
                        "Folder of scenario files (default: the shipped " + scenarios_dir + ")");

  CompareOptions compare_options;
  std::string compare_a, compare_b, compare_plot;
  CLI::App* compare = app.add_subcommand(
      "compare",
      "The largest difference per column of two runs on the same time grid, and where it "
      "happens (co-simulation against monolithic, one scheme against another, before and after "
      "a change)");
  compare->add_option("run_a", compare_a, "A run folder (its trajectory.csv) or a CSV file")
      ->required();
  compare->add_option("run_b", compare_b, "Another run folder or CSV file")->required();
  compare->add_option("--plot", compare_plot,
                      "PNG file to write (must not exist): |A - B| of every column over time");

  app.add_subcommand("help", "Print this help, or a command's: kneecosim help COMMAND");
  if (const int status = HandleCommandWord(app, argc, argv); status >= 0) return status;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    if (error.get_exit_code() == 0) return app.exit(error);  // --help, --version
    fmt::print(stderr, "{}\n", DescribeParseError(app, error));
    return 2;
  }
  run_options.out_given = run_out->count() > 0;
  run_options.given = GivenOptions(*run);
  try {
    if (security_action) return security_action();
    if (inspect_action) return inspect_action();
    if (animate_action) return animate_action();
    if (dashboard_action) return dashboard_action();
    if (run->parsed()) return Run(run_options);
    if (resume->parsed()) {
      if (!resume_overrides.empty()) {
        throw ConfigError(fmt::format(
            "resume --set {}: a resumed run keeps the scenario it started with (the checkpoint "
            "is of that scenario); to change a key, start a new run: kneecosim run SCENARIO "
            "--set {} ({} names its scenario_file and overrides)",
            resume_overrides.front(), resume_overrides.front(),
            (resume_options.folder / "run.json").string()));
      }
      InstallStopSignalHandlers();
      return ResumeRun(resume_options);
    }
    if (scenarios->parsed()) return RunScenariosCommand(scenarios_dir);
    if (compare->parsed()) {
      compare_options.a = compare_a;
      compare_options.b = compare_b;
      compare_options.plot = compare_plot;
      return RunCompareCommand(compare_options);
    }
    if (figures->parsed()) {
      if (figures_out.empty())
        throw ConfigError("--out \"\": an empty folder name; give a new folder");
      const fs::path folder = CreateOutputFolder(figures_out, "figures", false);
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
