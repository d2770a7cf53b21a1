#include "process/participant_main.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>
#include <variant>

#include "dds/shm_cleanup.h"
#include "model/errors.h"
#include "process/dds_cli.h"
#include "process/signals.h"

namespace kneecosim {

namespace {

/// Removes stale Fast DDS shared-memory files on destruction (dds/shm_cleanup.h).
struct SharedMemoryCleanupAtExit {
  ~SharedMemoryCleanupAtExit() { CleanStaleSharedMemory(); }
};

// ---- Test hooks: environment variables read here only, never set by kneecosim itself
// (docs/faults.md#test-hooks-environment-variables). They let the fault-injection suite
// (tests/faults) drive the real executables into faults that a correct build never produces.

/// KNEECOSIM_FAULT_INJECT=ROLE:STEP:nan|inf: after step STEP, the participant of ROLE replaces
/// the first value of its new state (q, or the crank's theta) by NaN or +Inf and checks it like
/// every state (CheckFiniteState): the run then fails as it would for a real NaN.
struct FaultInjection {
  std::int64_t step = 0;
  double value = 0.0;
};

std::optional<FaultInjection> ReadFaultInjection(Role role) {
  const char* text = std::getenv("KNEECOSIM_FAULT_INJECT");
  if (text == nullptr || *text == '\0') return std::nullopt;
  const std::string spec = text;
  const auto first = spec.find(':');
  const auto second = spec.find(':', first == std::string::npos ? 0 : first + 1);
  const std::string usage = fmt::format(
      "KNEECOSIM_FAULT_INJECT={}: expected ROLE:STEP:nan|inf, e.g. left_leg:500:nan (a test "
      "hook)",
      spec);
  if (first == std::string::npos || second == std::string::npos) throw ConfigError(usage);
  const std::string role_name = spec.substr(0, first);
  const std::string kind = spec.substr(second + 1);
  std::int64_t step = 0;
  try {
    std::size_t used = 0;
    step = std::stoll(spec.substr(first + 1, second - first - 1), &used);
    if (used != second - first - 1 || step < 0) throw ConfigError(usage);
  } catch (const std::logic_error&) {
    throw ConfigError(usage);
  }
  if (kind != "nan" && kind != "inf") throw ConfigError(usage);
  if (role_name != RoleName(Role::kLeftLeg) && role_name != RoleName(Role::kRightLeg) &&
      role_name != RoleName(Role::kCrank)) {
    throw ConfigError(usage);
  }
  if (role_name != RoleName(role)) return std::nullopt;
  return FaultInjection{step, kind == "nan" ? std::numeric_limits<double>::quiet_NaN()
                                            : std::numeric_limits<double>::infinity()};
}

/// The participant, with the injected fault after one step.
class FaultInjectingParticipant final : public ForwardingParticipant {
 public:
  FaultInjectingParticipant(std::unique_ptr<Participant> inner, const Scenario& scenario,
                            FaultInjection fault)
      : ForwardingParticipant(std::move(inner)), step_s_(scenario.cosim.step_s), fault_(fault) {}
  std::vector<Sample> Integrate(const WindowInputs& inputs) override {
    std::vector<Sample> outputs = ForwardingParticipant::Integrate(inputs);
    for (Sample& sample : outputs) {
      const std::int64_t step = StepOf(sample);
      if (step != fault_.step + 1) continue;
      double& first = std::holds_alternative<LegState>(sample)
                          ? std::get<LegState>(sample).q_rad
                          : std::get<CrankState>(sample).theta_rad;
      first = fault_.value;
      const double state[] = {first};
      CheckFiniteState(role(), step, static_cast<double>(step) * step_s_, state);
    }
    return outputs;
  }

 private:
  double step_s_;
  FaultInjection fault_;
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
  app.set_version_flag("--version", program_dashed + " " + BuildId(),
                       "Print the build id (what the orchestrator checks) and exit");
  DdsOptions options;
  options.join_timeout_s = 30.0;
  std::string transport = kDefaultDdsTransport;
  app.add_option("--domain", options.domain_id, "DDS domain id")->check(WholeNumberIn(0, 232));
  app.add_option("--run-id", options.run_id,
                 "Join only the run with this id (default: the run of whichever orchestrator "
                 "answers first)");
  app.add_option("--dds-transport", transport, kDdsTransportHelp)
      ->check(OneOf(DdsTransportChoices()));
  app.add_option("--join-timeout", options.join_timeout_s,
                 "Seconds to wait for an orchestrator to acknowledge, configure and start the run")
      ->check(NumberAbove(0));
  app.add_option("--step-timeout", options.step_timeout_s,
                 "Seconds to wait for the inputs of one step")
      ->check(NumberAbove(0));
  std::optional<FaultInjection> fault;
  AddMultihostOptions(app, options);
  options.identity = RoleName(role);
  // A test hook (tests/secure): another role's certificate, to check that access control
  // refuses a writer on a topic that certificate may not publish.
  app.add_option("--security-identity", options.identity)->group("");
  app.add_flag("--quiet", options.quiet, "Print only errors (no line when the run is done)");
  try {
    app.parse(argc, argv);
    options.transport = ParseDdsTransport(transport);
    if (!options.run_id.empty()) ValidateRunId(options.run_id);
    ValidateMultihostOptions(options);
    fault = ReadFaultInjection(role);
  } catch (const CLI::ParseError& error) {
    return ReportParseError(app, error, program_dashed);
  } catch (const ConfigError& error) {
    fmt::print(stderr, "{}: {}\n", program_dashed, error.what());
    return 2;
  }

  const ParticipantFactory with_fault = [&](const Scenario& scenario) {
    std::unique_ptr<Participant> participant = factory(scenario);
    if (!fault) return participant;
    return std::unique_ptr<Participant>(
        std::make_unique<FaultInjectingParticipant>(std::move(participant), scenario, *fault));
  };
  try {
    CleanStaleSharedMemory();  // what killed processes left behind
    const SharedMemoryCleanupAtExit cleanup_at_exit;
    // A second signal too must reach the node: it tells the others first.
    InstallStopSignalHandlers(SecondStopSignal::kDelivered);
    DdsParticipantNode node(role, options);
    // Test hook: KNEECOSIM_TEST_PROTOCOL_VERSION and KNEECOSIM_TEST_BUILD_ID make this process
    // announce another identity (docs/faults.md#test-hooks-environment-variables).
    const char* test_protocol = std::getenv("KNEECOSIM_TEST_PROTOCOL_VERSION");
    const char* test_build = std::getenv("KNEECOSIM_TEST_BUILD_ID");
    if (test_protocol != nullptr || test_build != nullptr) {
      node.SetIdentityForTest(test_protocol != nullptr ? static_cast<std::uint32_t>(std::strtoul(
                                                             test_protocol, nullptr, 10))
                                                       : kProtocolVersion,
                              test_build != nullptr ? test_build : BuildId());
    }
    // Ended before the node it refers to is destroyed.
    const StopSubscription stop([&node, &program_dashed](int signal) {
      node.RequestStop(fmt::format("{}: interrupted by SIG{} ({})", program_dashed,
                                   sigabbrev_np(signal), strsignal(signal)));
    });
    const ParticipantRunSummary summary = node.Run(with_fault);
    if (options.quiet) return 0;
    fmt::print("{}: run {} done: {} steps{}{}\n", program_dashed, summary.run_id, summary.steps,
               summary.foreign_samples > 0
                   ? fmt::format(" ({} samples of other runs ignored)", summary.foreign_samples)
                   : "",
               summary.unknown_writer_samples > 0
                   ? fmt::format(" ({} samples from unknown writers ignored)",
                                 summary.unknown_writer_samples)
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
