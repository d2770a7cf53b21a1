// `kneecosim animate`: checks the run folder, then has the plot script draw and encode.

#include "app/animate_command.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "model/errors.h"
#include "orchestrator/output.h"
#include "process/dds_cli.h"

namespace kneecosim {
namespace {

namespace fs = std::filesystem;

struct AnimateOptions {
  std::string run_dir;
  std::string format = "mp4";
  bool format_given = false;  ///< else taken from --out's extension (.gif), or mp4
  std::string out;            ///< default RUN_DIR/animation.<format>
};

constexpr const char* kValidRunDir =
    "expected the output folder of one `kneecosim run` (with run.json and trajectory.csv)";

/// Throws ConfigError unless `dir` is the folder of one completed run.
void CheckRunFolder(const fs::path& dir) {
  std::error_code error;
  if (!fs::exists(dir, error)) {
    throw ConfigError(fmt::format("animate {}: no such folder; {}", dir.string(), kValidRunDir));
  }
  if (!fs::is_directory(dir, error)) {
    throw ConfigError(fmt::format("animate {}: not a folder; {}", dir.string(), kValidRunDir));
  }
  const fs::path run_json = dir / "run.json";
  std::ifstream in(run_json);
  if (!in) {
    throw ConfigError(
        fmt::format("animate {}: not a run folder (no run.json); {}", dir.string(), kValidRunDir));
  }
  const nlohmann::json record = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (record.is_discarded() || !record.is_object()) {
    throw ConfigError(
        fmt::format("animate {}: run.json is not valid JSON; {}", dir.string(), kValidRunDir));
  }
  if (record.contains("sweep")) {
    throw ConfigError(fmt::format(
        "animate {}: a sweep folder; animate one of its points (a sub-folder such as {})",
        dir.string(), (dir / "<key>_<value>").string()));
  }
  if (!record.contains("parameters")) {
    throw ConfigError(
        fmt::format("animate {}: run.json has no \"parameters\"; {}", dir.string(), kValidRunDir));
  }
  if (!fs::exists(dir / "trajectory.csv", error)) {
    throw ConfigError(fmt::format(
        "animate {}: no trajectory.csv{}; animate a completed run", dir.string(),
        fs::exists(dir / "trajectory.csv.partial", error) ? " (the run was aborted)" : ""));
  }
}

int RunAnimate(AnimateOptions options) {
  const fs::path dir = options.run_dir;
  CheckRunFolder(dir);
  if (!options.format_given && fs::path(options.out).extension() == ".gif") options.format = "gif";
  const fs::path out = options.out.empty() ? dir / fmt::format("animation.{}", options.format)
                                           : fs::path(options.out);
  if (out.extension() != "." + options.format) {
    throw ConfigError(fmt::format("--out {}: --format {} needs a file name ending in .{}",
                                  out.string(), options.format, options.format));
  }
  std::error_code error;
  if (fs::exists(out, error)) {
    throw ConfigError(fmt::format(
        "--out {}: the file exists already; kneecosim never writes over it: choose another --out",
        out.string()));
  }
  const fs::path out_folder = out.has_parent_path() ? out.parent_path() : fs::path(".");
  if (!fs::is_directory(out_folder, error)) {
    throw ConfigError(
        fmt::format("--out {}: no folder {} to write it in", out.string(), out_folder.string()));
  }
  PlotCommand command;
  command.arguments = {"animate",
                       "--csv",
                       (dir / "trajectory.csv").string(),
                       "--run-json",
                       (dir / "run.json").string(),
                       "--out",
                       out.string(),
                       "--format",
                       options.format};
  command.timeout = std::chrono::hours(1);  // about 1 s of drawing per second of run, 30 fps
  if (!RunPlotScript(command)) return 1;
  fmt::print("animation: {}\n", out.string());
  return 0;
}

}  // namespace

void AddAnimateCommand(CLI::App& app, std::function<int()>& action) {
  const auto options = std::make_shared<AnimateOptions>();
  CLI::App* animate = app.add_subcommand(
      "animate",
      "Stick-figure animation of a finished run at real time (legs, crank, knee and crank "
      "angles): planar leg geometry for crank.kinematics = planar, a schematic for the cosine "
      "map; drawn by matplotlib, encoded by ffmpeg");
  animate->add_option("run_dir", options->run_dir, "The run's output folder (of `kneecosim run`)")
      ->required();
  animate->add_option("--format", options->format, "mp4 (H.264, 30 fps) or gif (20 fps)")
      ->check(OneOf({"mp4", "gif"}));
  animate->add_option("--out", options->out,
                      "Video file to write (must not exist); default RUN_DIR/animation.FORMAT");
  animate->callback([options, animate, &action] {
    options->format_given = animate->count("--format") > 0;
    action = [options] { return RunAnimate(*options); };
  });
}

}  // namespace kneecosim
