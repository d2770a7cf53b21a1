#include "orchestrator/run_recorder.h"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <vector>

#include "config/scenario_loader.h"
#include "model/errors.h"
#include "orchestrator/output.h"
#include "orchestrator/participants.h"
#include "orchestrator/progress.h"
#include "process/signals.h"
#include "runtime/monolithic.h"

namespace kneecosim {

namespace fs = std::filesystem;

namespace {

nlohmann::ordered_json LocalParticipants() {
  nlohmann::ordered_json participants = nlohmann::ordered_json::array();
  for (const Role role : kAllRoles) {
    participants.push_back({{"role", RoleName(role)}, {"host", HostName()}, {"pid", getpid()}});
  }
  return participants;
}

/// The steps the terminal summary shows: a tenth, a fifth, half and all of the run (1, 2, 5 and
/// 10 s for a 10 s run), on the step grid.
std::vector<std::int64_t> SummarySteps(const Scenario& scenario) {
  std::vector<std::int64_t> steps;
  const std::int64_t count = scenario.StepCount();
  for (const double fraction : {0.1, 0.2, 0.5, 1.0}) {
    const auto step =
        static_cast<std::int64_t>(std::llround(fraction * static_cast<double>(count)));
    if (step > 0 && (steps.empty() || step > steps.back())) steps.push_back(step);
  }
  return steps;
}

/// True if the crank is coupled to the knees (it then moves them and is worth showing).
bool CrankCoupled(const Scenario& scenario) {
  return scenario.crank.cleat_stiffness != 0.0 || scenario.crank.cleat_damping != 0.0;
}

/// The rows of SummarySteps, for the summary on stdout; the crank's columns when it is coupled.
void PrintSummary(const Scenario& scenario, const std::map<std::int64_t, TrajectoryRow>& marks) {
  if (marks.empty()) return;
  const bool crank = CrankCoupled(scenario);
  // Enough decimals for the first row's time (0.05 s in a 0.5 s run).
  const double first_t = marks.begin()->second.t_s;
  const int decimals =
      first_t >= 0.1 ? 2 : std::min(9, 1 + static_cast<int>(std::ceil(-std::log10(first_t))));
  const int width = std::max(6, decimals + 4);
  fmt::print("{:>{}}  {:>12}  {:>12}  {:>12}  {:>12}{}\n", "t (s)", width, "left q", "left q'",
             "right q", "right q'",
             crank ? fmt::format("  {:>12}  {:>12}", "crank theta", "crank theta'") : "");
  for (const auto& [step, row] : marks) {
    fmt::print(
        "{:>{}.{}f}  {:>12.8f}  {:>12.8f}  {:>12.8f}  {:>12.8f}{}\n", row.t_s, width, decimals,
        row.left_q, row.left_qdot, row.right_q, row.right_qdot,
        crank ? fmt::format("  {:>12.8f}  {:>12.8f}", row.crank_theta, row.crank_omega) : "");
  }
}

/// What the model was doing when the solver gave up, and what to try, ahead of the solver's own
/// words (which stay, at the end). Other failures are returned as they are.
std::string ExplainFailure(const std::string& error) {
  if (error.find("CVode") == std::string::npos && error.find("ERKStep") == std::string::npos) {
    return error;
  }
  struct Subject {
    const char* role;
    const char* what;
  };
  static const Subject kSubjects[] = {
      {"left_leg", "the left knee's equation (J q'' + a q' + b q^3 = c T(t, x) + u)"},
      {"right_leg", "the right knee's equation (J q'' + a q' + b q^3 = c_right T(t - tau, x) + u)"},
      {"crank", "the crank's equation (I theta'' + d_c theta' = pedal torques)"},
      {"monolithic", "the coupled knees and crank"},
      {"reference", "the coupled knees and crank"},
  };
  std::size_t first = std::string::npos;
  const char* what = "the model's equations";
  for (const Subject& subject : kSubjects) {
    const std::size_t at = error.find(subject.role);
    if (at < first) {
      first = at;
      what = subject.what;
    }
  }
  return fmt::format(
      "the solver could not integrate {}: the motion grows too fast to follow (a gain or "
      "parameter far from the paper's J = a = b = c = 1?); try values closer to the paper's "
      "(model.c, model.c_right, model.J, model.a, model.b, crank.*), or a looser cosim.rtol / "
      "cosim.atol. Solver: {}",
      what, error);
}

/// run.json's "scheme": the co-simulation scheme and what its windows took (docs/waveform.md).
nlohmann::ordered_json SchemeJson(const Scenario& scenario, const SteppingStats& stats) {
  const SchemeStats& s = stats.scheme;
  nlohmann::ordered_json json;
  json["name"] = CosimSchemeName(scenario.cosim.scheme);
  json["window_steps"] = scenario.WindowSteps();
  if (scenario.cosim.scheme == CosimScheme::kWaveform) {
    json["tolerance"] = scenario.cosim.tolerance;
    json["max_iterations"] = scenario.cosim.max_iterations;
  } else {
    json["extrapolation"] = scenario.cosim.extrapolation_order;
  }
  json["windows"] = s.windows;
  json["iterations_per_window_mean"] = s.MeanIterations();
  json["iterations_per_window_max"] = s.max_iterations;
  nlohmann::ordered_json histogram = nlohmann::ordered_json::object();
  for (std::size_t i = 0; i < s.iteration_histogram.size(); ++i) {
    if (s.iteration_histogram[i] > 0) histogram[std::to_string(i)] = s.iteration_histogram[i];
  }
  json["iterations_histogram"] = histogram;
  json["exchanges_per_step"] = s.ExchangesPerStep(stats.steps);
  json["max_residual_accepted"] = s.max_residual_accepted;
  json["waveform_samples"] = s.waveforms;
  return json;
}

/// One line on the scheme, after the run's summary.
void PrintScheme(const Scenario& scenario, const SteppingStats& stats) {
  const SchemeStats& s = stats.scheme;
  if (scenario.cosim.scheme == CosimScheme::kJacobi) {
    fmt::print("scheme: jacobi (extrapolation {}): one exchange per step\n",
               scenario.cosim.extrapolation_order);
    return;
  }
  fmt::print(
      "scheme: waveform, {} windows of {} steps: {:.2f} iterations per window (max {}), {:.4f} "
      "exchanges per step, largest residual accepted {:.2g} (tolerance {:.2g})\n",
      s.windows, scenario.WindowSteps(), s.MeanIterations(), s.max_iterations,
      s.ExchangesPerStep(stats.steps), s.max_residual_accepted, scenario.cosim.tolerance);
}

/// run.json's fields known before the stepping.
nlohmann::ordered_json RunJsonHead(const RunDescription& description) {
  const Scenario& scenario = description.scenario;
  nlohmann::ordered_json json;
  json["kneecosim_version"] = KNEECOSIM_VERSION;
  json["scenario"] = scenario.name;
  json["scenario_file"] = description.scenario_file.string();
  json["overrides"] = description.overrides;
  json["scenario_hash"] = ScenarioHash(scenario);
  json["mode"] = RunModeName(description.mode);
  json["transport"] = RunTransportName(description.transport);
  if (!description.run_id.empty()) json["run_id"] = description.run_id;
  json["started_at"] = UtcTimestamp();
  return json;
}

/// The resumes of the run so far: the checkpoint's, and this one if it is one.
nlohmann::ordered_json Resumes(const RunDescription& description) {
  if (description.resume == nullptr) return nlohmann::ordered_json::array();
  nlohmann::ordered_json resumes = description.resume->resumes;
  resumes.push_back({{"from_step", description.resume->checkpoint.point.step},
                     {"from_window", description.resume->checkpoint.point.window},
                     {"previous_run_id", description.resume->run_id},
                     {"checkpoint_written_at", description.resume->written_at},
                     {"resumed_at", UtcTimestamp()}});
  return resumes;
}

/// The checkpoint file of a run: every restart point passes through it; the newest goes to
/// the file at most every checkpoint_interval_s (and when the run aborts), the rows up to it
/// flushed first.
class CheckpointRecorder {
 public:
  CheckpointRecorder(const RunDescription& description, const fs::path& folder,
                     const nlohmann::ordered_json& resumes, TrajectoryWriter& writer,
                     const nlohmann::ordered_json& extra)
      : folder_(folder),
        writer_(writer),
        extra_(extra),
        policy_(description.checkpoint_interval_s),
        loop_before_(description.resume != nullptr ? description.resume->loop_wall_time_s : 0.0),
        written_step_(description.resume != nullptr ? description.resume->checkpoint.point.step
                                                    : -1),
        loop_started_(std::chrono::steady_clock::now()) {
    // What every checkpoint file of this run says besides its restart point.
    file_.build_id = description.build_id;
    file_.run_id = description.run_id;
    // Absolute: kneecosim resume may run from another folder.
    file_.scenario_file = description.scenario_file.empty()
                              ? std::string()
                              : fs::absolute(description.scenario_file).lexically_normal().string();
    file_.overrides = description.overrides;
    file_.scenario_hash = ScenarioHash(description.scenario);
    file_.mode = description.mode;
    file_.transport = description.transport;
    file_.dds = description.dds;
    file_.resumes = resumes;
  }

  /// The stepping's CheckpointCallback.
  CheckpointCallback Callback() {
    return [this](std::int64_t step, const std::function<RecorderCheckpoint()>& take, bool final) {
      Passed(step, take, final);
    };
  }
  const CheckpointPolicy& policy() const { return policy_; }
  /// The newest restart point in the file (-1: none).
  std::int64_t written_step() const { return written_step_; }
  double loop_before() const { return loop_before_; }

 private:
  void Passed(std::int64_t step, const std::function<RecorderCheckpoint()>& take, bool final) {
    if (step + 1 == writer_.rows()) bytes_at_.emplace(step, writer_.bytes());
    if (step <= written_step_ || (!final && !policy_.Due())) return;
    const auto bytes = bytes_at_.find(step);
    if (bytes == bytes_at_.end()) return;  // its length is not known: keep the file there is
    const auto t0 = std::chrono::steady_clock::now();
    try {
      writer_.Flush();
      file_.checkpoint = take();
      file_.trajectory_bytes = bytes->second;
      file_.loop_wall_time_s =
          loop_before_ + std::chrono::duration<double>(t0 - loop_started_).count();
      file_.restarts =
          extra_.contains("restarts") ? extra_["restarts"] : nlohmann::ordered_json::array();
      file_.written_at = UtcTimestamp();
      WriteCheckpoint(folder_, file_);
    } catch (const std::exception& error) {
      // A checkpoint is worth less than the run: said, and tried again at the next one.
      fmt::print(stderr, "kneecosim: cannot write the checkpoint: {}\n", error.what());
      return;
    }
    written_step_ = step;
    bytes_at_.erase(bytes_at_.begin(), bytes_at_.upper_bound(step));
    policy_.Written(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }

  const fs::path folder_;
  TrajectoryWriter& writer_;
  const nlohmann::ordered_json& extra_;
  CheckpointPolicy policy_;
  CheckpointFile file_;
  const double loop_before_;
  /// trajectory.csv.partial's length at each restart point passed since the last file written
  /// (a point passed again after a rollback has later rows behind it already).
  std::map<std::int64_t, std::uint64_t> bytes_at_;
  std::int64_t written_step_;
  const std::chrono::steady_clock::time_point loop_started_;
};

/// The trajectory file of a run (a resumed one goes on with its partial file), and the rows the
/// summary shows.
struct TrajectoryRecorder {
  explicit TrajectoryRecorder(const RunDescription& description, const fs::path& folder)
      : writer(description.resume != nullptr
                   ? TrajectoryWriter(folder, description.resume->checkpoint.point.step + 1,
                                      description.resume->trajectory_bytes)
                   : TrajectoryWriter(folder)) {
    for (const std::int64_t step : SummarySteps(description.scenario)) wanted.insert(step);
  }
  RowSink Sink() {
    return [this](std::int64_t step, const TrajectoryRow& row) {
      if (step < writer.rows()) return;  // recomputed after a rollback: the same bytes, written
      writer.Write(row);
      if (wanted.contains(step)) marks[step] = row;
    };
  }
  TrajectoryWriter writer;
  std::set<std::int64_t> wanted;
  std::map<std::int64_t, TrajectoryRow> marks;
};

/// run.json's fields of the outcome.
void AddOutcome(nlohmann::ordered_json& json, const RunDescription& description,
                const RecordedRun& result, const TrajectoryWriter& writer,
                const CheckpointRecorder& checkpoints, const nlohmann::ordered_json& resumes,
                const nlohmann::ordered_json& participants, const nlohmann::ordered_json& extra) {
  const Scenario& scenario = description.scenario;
  json["steps"] = result.completed ? result.stats.steps : writer.rows() > 0 ? writer.rows() - 1 : 0;
  json["rows"] = writer.rows();
  json["wall_time_s"] = 0.0;  // set once the plots are drawn
  json["loop_wall_time_s"] = result.stats.loop_wall_time_s;
  json["steps_per_second"] = result.stats.StepsPerSecond();
  if (description.mode == RunMode::kCosim) {
    json["checkpoints"] = {{"every_steps", scenario.CheckpointSteps()},
                           {"interval_s", description.checkpoint_interval_s},
                           {"written", checkpoints.policy().written()},
                           {"write_seconds", checkpoints.policy().seconds()},
                           {"file", result.completed ? "" : kCheckpointFileName}};
    if (!resumes.empty()) json["resumes"] = resumes;
    if (description.resume != nullptr) {
      json["loop_wall_time_s_before_resume"] = checkpoints.loop_before();
    }
  }
  json["participants"] = participants;
  json["trajectory"] = result.trajectory.filename().string();
  json["trajectory_sha256"] =
      result.completed ? result.trajectory_sha256 : Sha256OfFile(result.trajectory);
  json["status"] = result.completed ? "completed" : "aborted";
  if (!result.completed) json["reason"] = result.error;
  if (description.mode == RunMode::kCosim) json["scheme"] = SchemeJson(scenario, result.stats);
  for (const auto& [key, value] : extra.items()) json[key] = value;
  json["parameters"] = nlohmann::ordered_json::parse(ScenarioToJson(scenario));
}

/// trajectory.png of a completed run, named in run.json's "plots"; the time it took too.
void DrawPlots(nlohmann::ordered_json& json, const RunDescription& description,
               const RecordedRun& result, const fs::path& folder) {
  if (!result.completed || !description.make_plots) return;
  const auto started = std::chrono::steady_clock::now();
  if (DrawTrajectoryPlot(
          result.trajectory, folder / "trajectory.png",
          fmt::format("{} ({}, {})", description.scenario.name, RunModeName(description.mode),
                      RunTransportName(description.transport)),
          CrankCoupled(description.scenario))) {
    json["plots"] = {"trajectory.png"};
    // What the plots add to the wall time: drawing after the data are complete.
    json["plots_wall_time_s"] =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  }
}

/// The paths of the outputs, on stdout.
void PrintPaths(const RecordedRun& result, const fs::path& folder,
                const nlohmann::ordered_json& json) {
  fmt::print("trajectory: {}\nrun record: {}\n", result.trajectory.string(),
             (folder / "run.json").string());
  if (json.contains("plots")) fmt::print("plot:       {}\n", (folder / "trajectory.png").string());
}

/// A completed run on stdout: the summary rows, the speed, the scheme, the paths.
void PrintCompleted(const RunDescription& description, const RecordedRun& result,
                    const std::map<std::int64_t, TrajectoryRow>& marks, const fs::path& folder,
                    const nlohmann::ordered_json& json) {
  const Scenario& scenario = description.scenario;
  const SteppingStats& stats = result.stats;
  PrintSummary(scenario, marks);
  if (stats.first_step > 0) {
    fmt::print("{}: {} steps (resumed at step {} of {}) in {:.3f} s ({:.0f} steps/s)\n",
               scenario.name, stats.steps - stats.first_step, stats.first_step, stats.steps,
               stats.loop_wall_time_s, stats.StepsPerSecond());
  } else {
    fmt::print("{}: {} steps in {:.3f} s ({:.0f} steps/s)\n", scenario.name, stats.steps,
               stats.loop_wall_time_s, stats.StepsPerSecond());
  }
  if (description.mode == RunMode::kCosim) PrintScheme(scenario, stats);
  PrintPaths(result, folder, json);
}

/// An aborted run on stderr: why, where the partial output is, and how to go on.
void PrintAborted(const RunDescription& description, const RecordedRun& result,
                  const fs::path& folder, std::int64_t written_step) {
  const Scenario& scenario = description.scenario;
  fmt::print(stderr, "kneecosim: run aborted: {}\npartial output kept in {}\n", result.error,
             folder.string());
  if (result.error.find("did not converge in") != std::string::npos) {
    // The run is deterministic: resumed, the same window fails the same way. What works is a
    // new run with more iterations (or a looser tolerance), said as a command to copy.
    const Scenario defaults;
    std::string command = "kneecosim run " + description.scenario_file.string();
    for (const std::string& assignment : description.overrides) {
      if (assignment.rfind("cosim.max_iterations", 0) != 0 &&
          assignment.rfind("cosim.tolerance", 0) != 0) {
        command += " --set " + assignment;
      }
    }
    command +=
        fmt::format(" --set cosim.max_iterations={}",
                    std::max(2 * scenario.cosim.max_iterations, defaults.cosim.max_iterations));
    if (scenario.cosim.tolerance < defaults.cosim.tolerance) {
      command += fmt::format(" --set cosim.tolerance={:g}", defaults.cosim.tolerance);
    }
    fmt::print(
        stderr,
        "a resumed run would fail at the same window (runs are deterministic); start a "
        "new one with more iterations{}: {}\n",
        scenario.cosim.tolerance < defaults.cosim.tolerance ? " and the default tolerance" : "",
        command);
  } else if (written_step >= 0 && fs::exists(folder / kCheckpointFileName)) {
    fmt::print(stderr, "go on from step {} with: kneecosim resume {}\n", written_step,
               folder.string());
  }
}

}  // namespace

RecordedRun RecordRun(const RunDescription& description, const fs::path& folder,
                      const Stepper& stepper) {
  const Scenario& scenario = description.scenario;
  RecordedRun result;
  const auto started = std::chrono::steady_clock::now();
  nlohmann::ordered_json json = RunJsonHead(description);
  TrajectoryRecorder trajectory(description, folder);
  ProgressLine progress_line(scenario.name, scenario.StepCount(), scenario.cosim.step_s);
  // A stop signal (process/signals.h) ends the stepping here, on the error path below.
  const ProgressCallback progress = [&](const Progress& p) {
    ThrowIfStopRequested();
    if (description.show_progress) progress_line.Update(p.steps_done, p.window, p.iteration);
  };
  nlohmann::ordered_json participants = LocalParticipants();
  nlohmann::ordered_json extra = nlohmann::ordered_json::object();
  const nlohmann::ordered_json resumes = Resumes(description);
  CheckpointRecorder checkpoints(description, folder, resumes, trajectory.writer, extra);
  const StepIo io{
      trajectory.Sink(), progress,
      description.mode == RunMode::kCosim ? checkpoints.Callback() : CheckpointCallback{},
      description.resume != nullptr ? &description.resume->checkpoint : nullptr,
      WaitUntilOrStopped};
  try {
    result.stats = stepper(io, participants, extra);
    progress_line.Finish();
    result.trajectory = trajectory.writer.Commit();
    result.trajectory_sha256 = Sha256OfFile(result.trajectory);
    result.completed = true;
    RemoveCheckpoint(folder);  // complete: nothing to go on from
  } catch (const std::exception& error) {
    progress_line.Finish();
    result.error = ExplainFailure(error.what());
    result.trajectory = trajectory.writer.Abandon();
  }
  AddOutcome(json, description, result, trajectory.writer, checkpoints, resumes, participants,
             extra);
  DrawPlots(json, description, result, folder);
  // The whole run as its user waits for it, plots included (loop_wall_time_s: the stepping).
  json["wall_time_s"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  WriteRunJson(folder, json);

  if (description.quiet) return result;
  if (!result.completed) {
    PrintAborted(description, result, folder, checkpoints.written_step());
  } else if (description.paths_only) {
    PrintPaths(result, folder, json);
  } else {
    PrintCompleted(description, result, trajectory.marks, folder, json);
  }
  return result;
}

Stepper InProcessStepper(const Scenario& scenario, double pace) {
  return [scenario, pace](const StepIo& io, nlohmann::ordered_json&, nlohmann::ordered_json&) {
    return RunInProcessCosim(scenario, MakeParticipants(scenario), io, pace);
  };
}

namespace {

/// A stepper of the whole system in this process: RunMonolithic or RunReference.
template <class Run>
Stepper WholeSystemStepper(const Scenario& scenario, const char* role, Run run) {
  return [scenario, role, run](const StepIo& io, nlohmann::ordered_json& participants,
                               nlohmann::ordered_json&) {
    participants =
        nlohmann::ordered_json::array({{{"role", role}, {"host", HostName()}, {"pid", getpid()}}});
    return run(scenario, io.sink, io.progress);
  };
}

}  // namespace

Stepper MonolithicStepper(const Scenario& scenario) {
  return WholeSystemStepper(scenario, "monolithic", &RunMonolithic);
}

Stepper ReferenceStepper(const Scenario& scenario) {
  return WholeSystemStepper(scenario, "reference", &RunReference);
}

}  // namespace kneecosim
