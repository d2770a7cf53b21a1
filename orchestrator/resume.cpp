#include "orchestrator/resume.h"

#include <fmt/format.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "config/scenario_loader.h"
#include "dds/dds_options.h"
#include "model/errors.h"
#include "orchestrator/launcher.h"
#include "orchestrator/run_recorder.h"

namespace kneecosim {

namespace fs = std::filesystem;

void CheckResumable(const CheckpointFile& checkpoint, const Scenario& scenario,
                    const fs::path& folder) {
  const std::string file = (folder / kCheckpointFileName).string();
  if (checkpoint.build_id != BuildId()) {
    throw ConfigError(fmt::format(
        "{}: build_id = {}: the run was started by another build (this is {}); resume it with "
        "the build that started it",
        file, checkpoint.build_id, BuildId()));
  }
  const std::string hash = ScenarioHash(scenario);
  if (checkpoint.scenario_hash != hash) {
    throw ConfigError(fmt::format(
        "{}: scenario_hash = {}: {} with the run's overrides now hashes to {}: the scenario "
        "changed since the run started; restore it, or start a new run",
        file, checkpoint.scenario_hash, checkpoint.scenario_file, hash));
  }
  if (checkpoint.mode != RunMode::kCosim) {
    throw ConfigError(fmt::format("{}: mode = {}: only co-simulation runs resume", file,
                                  RunModeName(checkpoint.mode)));
  }
}

int ResumeRun(const ResumeOptions& options) {
  const fs::path& folder = options.folder;
  constexpr const char* kValid =
      "expected the output folder of a `kneecosim run` that stopped (run.json, "
      "trajectory.csv.partial and checkpoint in it)";
  std::error_code error;
  if (fs::is_regular_file(folder, error)) {
    throw ConfigError(
        fmt::format("resume {}: a file, not a run folder; {}{}", folder.string(), kValid,
                    folder.filename() == "run.json"
                        ? fmt::format(": kneecosim resume {}", folder.has_parent_path()
                                                                   ? folder.parent_path().string()
                                                                   : std::string("."))
                        : std::string()));
  }
  if (!fs::is_directory(folder, error)) {
    throw ConfigError(fmt::format("resume {}: no such folder; {}", folder.string(), kValid));
  }
  if (!fs::exists(folder / "run.json", error) &&
      !fs::exists(folder / "trajectory.csv.partial", error) &&
      !fs::exists(folder / kCheckpointFileName, error)) {
    throw ConfigError(fmt::format(
        "resume {}: not a run folder (no run.json, trajectory.csv.partial or checkpoint); {}",
        folder.string(), kValid));
  }
  if (fs::exists(folder / "trajectory.csv")) {
    throw ConfigError(
        fmt::format("{}: the run is complete (trajectory.csv is there); nothing to "
                    "resume",
                    folder.string()));
  }
  if (fs::exists(folder / "run.json")) {
    std::ifstream in(folder / "run.json");
    const auto json = nlohmann::json::parse(in, nullptr, false);
    if (!json.is_discarded() && json.value("status", "") == "completed") {
      throw ConfigError(
          fmt::format("{}: status = completed: the run is complete; nothing to "
                      "resume",
                      (folder / "run.json").string()));
    }
  }
  const std::optional<CheckpointFile> checkpoint = ReadCheckpoint(folder);
  if (!checkpoint) {
    throw ConfigError(fmt::format(
        "{}: no checkpoint file: the run stopped before its first restart point (or never "
        "stepped); start it again with kneecosim run",
        folder.string()));
  }
  const Scenario scenario = LoadScenario(checkpoint->scenario_file, checkpoint->overrides);
  CheckResumable(*checkpoint, scenario, folder);
  fmt::print(stderr, "kneecosim: resuming {} from step {} of {} (checkpoint written {})\n",
             folder.string(), checkpoint->checkpoint.point.step, scenario.StepCount(),
             checkpoint->written_at);

  if (checkpoint->transport == RunTransport::kDds) {
    DdsLaunch launch;
    launch.scenario_file = checkpoint->scenario_file;
    launch.overrides = checkpoint->overrides;
    launch.out_folder = folder;
    launch.options.domain_id =
        options.domain >= 0 ? options.domain : checkpoint->dds.value("domain", 0);
    launch.options.transport =
        ParseDdsTransport(checkpoint->dds.value("dds_transport", std::string("udp")));
    launch.options.run_id = MakeRunId();
    launch.options.security_dir = checkpoint->dds.value("security", std::string());
    launch.options.discovery_server = checkpoint->dds.value("discovery_server", std::string());
    launch.options.join_timeout_s = options.join_timeout_s;
    launch.options.pace = options.pace;
    launch.options.restarts = options.restarts;
    launch.options.rejoin_timeout_s = options.rejoin_timeout_s;
    launch.no_plots = options.no_plots;
    launch.checkpoint_interval_s = options.checkpoint_interval_s;
    launch.resume = true;
    return LaunchDdsRun(launch);
  }
  RunDescription description;
  description.scenario = scenario;
  description.scenario_file = checkpoint->scenario_file;
  description.overrides = checkpoint->overrides;
  description.mode = checkpoint->mode;
  description.transport = checkpoint->transport;
  description.run_id = checkpoint->run_id;
  description.make_plots = !options.no_plots;
  description.build_id = BuildId();
  description.checkpoint_interval_s = options.checkpoint_interval_s;
  description.resume = &*checkpoint;
  return RecordRun(description, folder, InProcessStepper(scenario, options.pace)).completed ? 0 : 1;
}

}  // namespace kneecosim
