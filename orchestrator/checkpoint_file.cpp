#include "orchestrator/checkpoint_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "model/errors.h"

namespace kneecosim {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

Json SampleToJson(const Sample& sample) {
  if (const auto* leg = std::get_if<LegState>(&sample)) {
    return Json::array({RoleName(leg->role), leg->step, leg->q_rad, leg->qdot_rad_s,
                        leg->qddot_rad_s2, leg->drive_torque, leg->kink_torque,
                        leg->kink_torque_rate});
  }
  const auto& c = std::get<CrankState>(sample);
  return Json::array({"crank", c.step, c.theta_rad, c.omega_rad_s, c.alpha_rad_s2, c.q_ref_rad[0],
                      c.q_ref_rad[1], c.q_ref_rate_rad_s[0], c.q_ref_rate_rad_s[1]});
}

Sample SampleFromJson(const Json& json) {
  const std::string role = json.at(0).get<std::string>();
  if (role == "crank") {
    if (json.size() != 9) throw ConfigError("a crank sample has 9 fields");
    CrankState c;
    c.step = json.at(1).get<std::int64_t>();
    c.theta_rad = json.at(2).get<double>();
    c.omega_rad_s = json.at(3).get<double>();
    c.alpha_rad_s2 = json.at(4).get<double>();
    c.q_ref_rad = {json.at(5).get<double>(), json.at(6).get<double>()};
    c.q_ref_rate_rad_s = {json.at(7).get<double>(), json.at(8).get<double>()};
    return c;
  }
  if (json.size() != 8) throw ConfigError("a leg sample has 8 fields");
  LegState leg;
  if (role == "left_leg") {
    leg.role = Role::kLeftLeg;
  } else if (role == "right_leg") {
    leg.role = Role::kRightLeg;
  } else {
    throw ConfigError(fmt::format("unknown role '{}' (left_leg, right_leg or crank)", role));
  }
  leg.step = json.at(1).get<std::int64_t>();
  leg.q_rad = json.at(2).get<double>();
  leg.qdot_rad_s = json.at(3).get<double>();
  leg.qddot_rad_s2 = json.at(4).get<double>();
  leg.drive_torque = json.at(5).get<double>();
  leg.kink_torque = json.at(6).get<double>();
  leg.kink_torque_rate = json.at(7).get<double>();
  return leg;
}

Json StatsToJson(const SchemeStats& s) {
  return {{"scheme", s.scheme},
          {"window_steps", s.window_steps},
          {"windows", s.windows},
          {"iterations", s.iterations},
          {"max_iterations", s.max_iterations},
          {"iteration_histogram", s.iteration_histogram},
          {"max_residual_accepted", s.max_residual_accepted},
          {"waveforms", s.waveforms}};
}

SchemeStats StatsFromJson(const Json& j) {
  SchemeStats s;
  s.scheme = j.at("scheme").get<std::string>();
  s.window_steps = j.at("window_steps").get<std::int64_t>();
  s.windows = j.at("windows").get<std::int64_t>();
  s.iterations = j.at("iterations").get<std::int64_t>();
  s.max_iterations = j.at("max_iterations").get<int>();
  s.iteration_histogram = j.at("iteration_histogram").get<std::vector<std::int64_t>>();
  s.max_residual_accepted = j.at("max_residual_accepted").get<double>();
  s.waveforms = j.at("waveforms").get<std::int64_t>();
  return s;
}

/// Writes all of `text` to `fd`, or only its first `limit` bytes followed by SIGKILL (test).
void WriteAll(int fd, const std::string& text, long limit, const fs::path& path) {
  std::size_t done = 0;
  const std::size_t end =
      limit >= 0 ? std::min(text.size(), static_cast<std::size_t>(limit)) : text.size();
  while (done < end) {
    const ssize_t n = ::write(fd, text.data() + done, end - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw Error(fmt::format("cannot write {}: {}", path.string(), std::strerror(errno)));
    }
    done += static_cast<std::size_t>(n);
  }
  if (limit >= 0) {
    ::fsync(fd);
    ::kill(::getpid(), SIGKILL);  // KNEECOSIM_TEST_KILL_IN_CHECKPOINT: a crash mid-write
  }
}

}  // namespace

std::string CheckpointToJson(const CheckpointFile& f) {
  Json json;
  json["format"] = kCheckpointFormat;
  json["build_id"] = f.build_id;
  json["run_id"] = f.run_id;
  json["scenario_file"] = f.scenario_file;
  json["overrides"] = f.overrides;
  json["scenario_hash"] = f.scenario_hash;
  json["mode"] = RunModeName(f.mode);
  json["transport"] = RunTransportName(f.transport);
  json["dds"] = f.dds;
  json["window"] = f.checkpoint.point.window;
  json["step"] = f.checkpoint.point.step;
  json["rows"] = f.checkpoint.point.step + 1;
  json["trajectory_bytes"] = f.trajectory_bytes;
  json["loop_wall_time_s"] = f.loop_wall_time_s;
  json["written_at"] = f.written_at;
  json["restarts"] = f.restarts;
  json["resumes"] = f.resumes;
  json["scheme_stats"] = StatsToJson(f.checkpoint.stats);
  Json samples = Json::array();
  for (const Sample& sample : f.checkpoint.point.samples) samples.push_back(SampleToJson(sample));
  json["samples"] = samples;
  return json.dump(1) + "\n";
}

CheckpointFile CheckpointFromJson(const std::string& text, const std::string& source) {
  try {
    const Json json = Json::parse(text);
    if (json.at("format").get<int>() != kCheckpointFormat) {
      throw ConfigError(fmt::format("format {} (this build reads format {})",
                                    json.at("format").dump(), kCheckpointFormat));
    }
    CheckpointFile f;
    f.build_id = json.at("build_id").get<std::string>();
    f.run_id = json.at("run_id").get<std::string>();
    f.scenario_file = json.at("scenario_file").get<std::string>();
    f.overrides = json.at("overrides").get<std::vector<std::string>>();
    f.scenario_hash = json.at("scenario_hash").get<std::string>();
    f.mode = ParseRunMode(json.at("mode").get<std::string>(), "mode");
    f.transport = ParseRunTransport(json.at("transport").get<std::string>(), "transport");
    f.dds = json.at("dds");
    f.checkpoint.point.window = json.at("window").get<std::int64_t>();
    f.checkpoint.point.step = json.at("step").get<std::int64_t>();
    f.trajectory_bytes = json.at("trajectory_bytes").get<std::uint64_t>();
    f.loop_wall_time_s = json.at("loop_wall_time_s").get<double>();
    f.written_at = json.at("written_at").get<std::string>();
    f.restarts = json.at("restarts");
    f.resumes = json.at("resumes");
    f.checkpoint.stats = StatsFromJson(json.at("scheme_stats"));
    for (const Json& sample : json.at("samples")) {
      f.checkpoint.point.samples.push_back(SampleFromJson(sample));
    }
    return f;
  } catch (const nlohmann::json::exception& error) {
    throw ConfigError(fmt::format("{}: not a kneecosim checkpoint: {}", source, error.what()));
  } catch (const ConfigError& error) {
    throw ConfigError(fmt::format("{}: not a kneecosim checkpoint: {}", source, error.what()));
  }
}

void WriteCheckpoint(const fs::path& folder, const CheckpointFile& file) {
  const fs::path temporary = folder / "checkpoint.partial";
  const std::string text = CheckpointToJson(file);
  long limit = -1;
  if (const char* hook = std::getenv("KNEECOSIM_TEST_KILL_IN_CHECKPOINT")) {
    // "N": the N-th checkpoint written by this process is cut after half its bytes.
    static long count = 0;
    if (++count == std::strtol(hook, nullptr, 10)) limit = static_cast<long>(text.size() / 2);
  }
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw Error(fmt::format("cannot write {}: {}", temporary.string(), std::strerror(errno)));
  }
  try {
    WriteAll(fd, text, limit, temporary);
    if (::fsync(fd) != 0) {
      throw Error(fmt::format("cannot sync {}: {}", temporary.string(), std::strerror(errno)));
    }
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  fs::rename(temporary, folder / kCheckpointFileName);
}

std::optional<CheckpointFile> ReadCheckpoint(const fs::path& folder) {
  const fs::path path = folder / kCheckpointFileName;
  if (!fs::exists(path)) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(fmt::format("{}: cannot be read", path.string()));
  std::stringstream text;
  text << in.rdbuf();
  return CheckpointFromJson(text.str(), path.string());
}

void RemoveCheckpoint(const fs::path& folder) {
  std::error_code ignored;
  fs::remove(folder / kCheckpointFileName, ignored);
  fs::remove(folder / "checkpoint.partial", ignored);
}

bool CheckpointPolicy::Due() {
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_).count() < interval_) return false;
  last_ = now;
  return true;
}

}  // namespace kneecosim
