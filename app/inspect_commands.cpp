// `kneecosim topics | echo | hz | record`: the command-line face of watch/inspect.h.

#include "app/inspect_commands.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <memory>
#include <string>

#include "dds/dds_options.h"
#include "process/dds_cli.h"
#include "watch/inspect.h"

namespace kneecosim {
namespace {

/// What every inspection command is told.
struct CommonOptions {
  int domain = 0;
  std::string dds_transport = kDefaultDdsTransport;
  std::string run_id;
  std::string security_dir;      ///< authenticate as `observer` (kneecosim security init DIR)
  std::string discovery_server;  ///< HOST:PORT; the tool is a SUPER_CLIENT there
};

/// Everything the four commands are told (filled while parsing, read by the action).
struct InspectCommandOptions {
  CommonOptions common;
  double discovery_s = 2.0;
  inspect::EchoOptions echo;
  std::string echo_format = "text";
  inspect::HzOptions hz;
  std::string record_out;
  std::string record_format = "csv";
  inspect::RecordOptions record;
};

void AddCommonOptions(CLI::App* command, CommonOptions& common, bool with_run_id) {
  command->add_option("--domain", common.domain, "DDS domain id of the run")
      ->check(WholeNumberIn(0, 232));
  command->add_option("--dds-transport", common.dds_transport, kDdsTransportHelp)
      ->check(OneOf(DdsTransportChoices()));
  if (with_run_id) {
    command->add_option("--run-id", common.run_id, "Only samples of this run (default: any)");
  }
  command->add_option("--security", common.security_dir,
                      "Watch a secured run: the DDS Security folder of `kneecosim security init "
                      "DIR`, used with its observer certificate (reads every topic, writes none)");
  command->add_option("--discovery-server", common.discovery_server,
                      "Watch a run that uses the Fast DDS Discovery Server at HOST:PORT (joins it "
                      "as a super client, which learns of every participant)");
}

DdsOptions ToDdsOptions(const CommonOptions& common) {
  DdsOptions dds;
  dds.domain_id = common.domain;
  dds.transport = ParseDdsTransport(common.dds_transport);
  if (!common.run_id.empty()) ValidateRunId(common.run_id);
  dds.run_id = common.run_id;
  dds.security_dir = common.security_dir;
  dds.identity = "observer";
  dds.discovery_server = common.discovery_server;
  dds.discovery_super_client = true;
  ValidateMultihostOptions(dds);
  return dds;
}

}  // namespace

void AddInspectCommands(CLI::App& app, std::function<int()>& action) {
  const auto options = std::make_shared<InspectCommandOptions>();

  CLI::App* topics = app.add_subcommand(
      "topics",
      "List the participants (role, host, pid, run id) and topics (type, writers, readers, QoS) "
      "of a DDS domain, from live discovery");
  AddCommonOptions(topics, options->common, false);
  topics->add_option("--wait", options->discovery_s, "Seconds to listen to discovery (default 2)")
      ->check(NumberAbove(0));
  topics->callback([options, &action] {
    action = [options] {
      return inspect::RunTopics(ToDdsOptions(options->common), options->discovery_s);
    };
  });

  CLI::App* echo = app.add_subcommand(
      "echo",
      "Print the samples of a kneecosim topic as they arrive, one line per point (a waveform "
      "sample of a window of 100 steps: 100 lines) (passive)");
  echo->add_option("topic", options->echo.topic,
                   fmt::format("Topic: {}", fmt::join(inspect::ProjectTopicNames(), ", ")))
      ->required();
  AddCommonOptions(echo, options->common, true);
  echo->add_option("--count", options->echo.count,
                   "Stop after N samples, each printed as one line per point of its waveform "
                   "(default: until Ctrl-C)")
      ->check(WholeNumberIn(0));
  echo->add_option("--format", options->echo_format, "text (default), json or csv")
      ->check(OneOf({"text", "json", "csv"}));
  echo->add_option("--timeout", options->echo.timeout_s,
                   "Exit 1 if --count samples have not arrived within S seconds (default: wait)")
      ->check(NumberAbove(0, true));
  echo->callback([options, &action] {
    action = [options] {
      inspect::EchoOptions echo_options = options->echo;
      echo_options.format = inspect::ParseEchoFormat(options->echo_format);
      inspect::ValidateTopic(echo_options.topic);
      return inspect::RunEcho(ToDdsOptions(options->common), echo_options);
    };
  });

  CLI::App* hz = app.add_subcommand(
      "hz", "Sample rate of a kneecosim topic and the spread of its inter-arrival times");
  hz->add_option("topic", options->hz.topic,
                 fmt::format("Topic: {}", fmt::join(inspect::ProjectTopicNames(), ", ")))
      ->required();
  AddCommonOptions(hz, options->common, true);
  hz->add_option("--window", options->hz.window_s,
                 "Moving window and print period in seconds (default 1)")
      ->check(NumberAbove(0));
  hz->add_option("--count", options->hz.count, "Stop after N windows (default: until Ctrl-C)")
      ->check(WholeNumberIn(0));
  hz->add_option("--timeout", options->hz.timeout_s,
                 "Exit 1 if the --count windows (without --count: a first sample) have not come "
                 "within S seconds (default: wait)")
      ->check(NumberAbove(0, true));
  hz->callback([options, &action] {
    action = [options] {
      inspect::ValidateTopic(options->hz.topic);
      return inspect::RunHz(ToDdsOptions(options->common), options->hz);
    };
  });

  CLI::App* record = app.add_subcommand(
      "record",
      "Write every topic of one run to files (CSV per topic or JSON lines) until it is done "
      "(passive; start it before or during the run, on any host of the domain)");
  record->add_option("--out", options->record_out, "New folder to write (must not exist)")
      ->required();
  AddCommonOptions(record, options->common, true);
  record->add_option("--format", options->record_format, "csv (default) or jsonl")
      ->check(OneOf({"csv", "jsonl"}));
  record->add_flag("--reliable-state", options->record.reliable_state,
                   "Read the per-step state topics RELIABLE too (lossless, slows the lockstep)");
  record
      ->add_option("--timeout", options->record.timeout_s,
                   "Exit 1 if no run is done within S seconds (default: wait, Ctrl-C stops)")
      ->check(NumberAbove(0, true));
  record->callback([options, &action] {
    action = [options] {
      inspect::RecordOptions record_options = options->record;
      record_options.format = inspect::ParseRecordFormat(options->record_format);
      record_options.out = options->record_out;
      return inspect::RunRecord(ToDdsOptions(options->common), record_options);
    };
  });
}

}  // namespace kneecosim
