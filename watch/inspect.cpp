// `kneecosim topics | echo | hz | record`: watching a run from the outside through the passive
// observer (dds/observer.h; watch/inspect.h, docs/inspection.md).

#include "watch/inspect.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "dds/observer.h"
#include "model/errors.h"
#include "process/signals.h"
#include "runtime/messages.h"

namespace kneecosim::inspect {

using Clock = std::chrono::steady_clock;
using observe::Decoded;
using observe::Field;
using observe::Row;
using topics::Topic;

namespace {

/// How often a waiting command looks at its stop conditions (SIGINT, count, timeout): every
/// wait is a condition-variable wait bounded by this.
constexpr std::chrono::milliseconds kPollPeriod{100};

// ---- Decoded samples printed as text, JSON or CSV.

/// `text` as a JSON string.
std::string JsonString(const std::string& text) {
  return nlohmann::json(text).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string CsvValue(const Field& field) {
  const std::string value = field.Text();
  if (value.find_first_of(",\"\n\r") == std::string::npos) return value;
  std::string out = "\"";
  for (const char c : value) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string FormatText(const Row& row) {
  std::string line;
  for (const Field& field : row) {
    if (!line.empty()) line += ' ';
    const std::string value = field.Text();
    const bool plain =
        !field.quoted() || (!value.empty() && value.find_first_of(" \"\n") == std::string::npos);
    line += std::string(field.name) + "=" + (plain ? value : JsonString(value));
  }
  return line;
}

std::string FormatJson(const Row& row) {
  std::string line = "{";
  for (const Field& field : row) {
    if (line.size() > 1) line += ',';
    line +=
        JsonString(field.name) + ":" + (field.quoted() ? JsonString(field.Text()) : field.Text());
  }
  return line + "}";
}

std::string FormatCsvHeader(const Row& row) {
  std::string line;
  for (const Field& field : row) line += (line.empty() ? "" : ",") + std::string(field.name);
  return line;
}

std::string FormatCsv(const Row& row) {
  std::string line;
  for (std::size_t i = 0; i < row.size(); ++i) line += (i == 0 ? "" : ",") + CsvValue(row[i]);
  return line;
}

/// The waveform (state) topics: what `record` must see every sample of.
bool IsStateTopic(const Topic& topic) { return topic.per_step; }

/// SIGINT / SIGTERM -> a flag and a wake-up of whoever waits on `changed`.
struct StopSignal {
  StopSignal(std::mutex& mutex, std::condition_variable& changed)
      : subscription([&mutex, &changed, this](int) {
          std::lock_guard lock(mutex);
          stopped = true;
          changed.notify_all();
        }) {}
  int installed = (InstallStopSignalHandlers(), 0);
  bool stopped = false;  ///< guarded by the mutex given
  StopSubscription subscription;
};

/// Prints one line to stdout at once (a pipe sees every sample as it arrives).
void PrintLine(const std::string& line) {
  std::fwrite(line.data(), 1, line.size(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);
}

std::string Describe(const DdsOptions& dds) {
  return fmt::format("domain {}, --dds-transport {}", dds.domain_id,
                     DdsTransportName(dds.transport));
}

std::string TopicFileStem(const std::string& topic) {
  std::string stem = topic;
  std::replace(stem.begin(), stem.end(), '/', '_');
  return stem;
}

}  // namespace

std::vector<std::string> ProjectTopicNames() {
  std::vector<std::string> names;
  for (const Topic& topic : topics::kTopics) names.emplace_back(topic.name);
  return names;
}

void ValidateTopic(const std::string& topic) {
  if (topics::FindTopic(topic) != nullptr) return;
  throw ConfigError(fmt::format("topic '{}': not a kneecosim topic; valid: {}", topic,
                                fmt::join(ProjectTopicNames(), ", ")));
}

EchoFormat ParseEchoFormat(const std::string& name) {
  if (name == "text") return EchoFormat::kText;
  if (name == "json") return EchoFormat::kJson;
  if (name == "csv") return EchoFormat::kCsv;
  throw ConfigError(fmt::format("--format {}: unknown format; valid: text, json, csv", name));
}

RecordFormat ParseRecordFormat(const std::string& name) {
  if (name == "csv") return RecordFormat::kCsv;
  if (name == "jsonl") return RecordFormat::kJsonl;
  throw ConfigError(fmt::format("--format {}: unknown format; valid: csv, jsonl", name));
}

// ---- topics

int RunTopics(const DdsOptions& dds, double discovery_s) {
  std::mutex mutex;
  std::condition_variable changed;
  StopSignal stop(mutex, changed);
  // Run ids come from participants' properties or user data when they carry one, else from the
  // samples they write (every sample carries its run id): passive readers on every project
  // topic attribute each sample's run id to its writer's participant.
  std::map<std::string, std::set<std::string>> run_ids;  // by GUID prefix
  observe::Observer observer(dds, true);
  for (const Topic& topic : topics::kTopics) {
    observer.Read(topic, !topic.per_step,
                  [&](const Topic&, Decoded&& decoded, const std::string& writer) {
                    if (decoded.run_id.empty()) return;
                    std::lock_guard lock(mutex);
                    run_ids[writer].insert(decoded.run_id);
                  });
  }
  fmt::print(stderr, "topics: listening to discovery for {} s ({})\n", discovery_s, Describe(dds));
  {
    std::unique_lock lock(mutex);
    changed.wait_for(lock, std::chrono::duration<double>(discovery_s),
                     [&] { return stop.stopped; });
  }
  const auto participants = observer.Participants();
  const auto endpoints = observer.Endpoints();
  std::map<std::string, std::set<std::string>> seen_run_ids;
  {
    std::lock_guard lock(mutex);
    seen_run_ids = run_ids;
  }

  struct ParticipantLine {
    std::string role, host, pid, run_id, name;
  };
  std::vector<ParticipantLine> lines;
  for (const auto& [prefix, entry] : participants) {
    ParticipantLine line;
    line.name = entry.name;
    if (entry.name == observe::kObserverName) {
      line.role = "observer (passive)";
    } else if (entry.name.rfind("kneecosim-", 0) == 0) {
      line.role = entry.name.substr(10);
    } else {
      line.role = "foreign";
    }
    const auto get = [&](const char* key) {
      const auto it = entry.identity.find(key);
      return it == entry.identity.end() ? std::string("-") : it->second;
    };
    line.host = get("host");
    line.pid = get("pid");
    line.run_id = get("run_id");
    if (line.run_id == "-") {
      const auto it = seen_run_ids.find(prefix);
      if (it != seen_run_ids.end()) line.run_id = fmt::format("{}", fmt::join(it->second, " "));
    }
    lines.push_back(line);
  }
  std::sort(lines.begin(), lines.end(), [](const auto& a, const auto& b) {
    return std::tie(a.role, a.host, a.pid) < std::tie(b.role, b.host, b.pid);
  });
  fmt::print("participants on domain {} ({}):\n", dds.domain_id, lines.size());
  fmt::print("  {:<20} {:<16} {:>8}  {}\n", "role", "host", "pid", "run id");
  for (const ParticipantLine& line : lines) {
    fmt::print("  {:<20} {:<16} {:>8}  {}\n", line.role, line.host, line.pid, line.run_id);
  }

  struct TopicLine {
    std::set<std::string> types;
    int writers = 0, readers = 0;
    std::set<std::string> reliability, durability;
  };
  std::map<std::string, TopicLine> topics;
  for (const observe::DiscoveredEndpoint& endpoint : endpoints) {
    TopicLine& line = topics[endpoint.topic];
    line.types.insert(endpoint.type_name);
    (endpoint.writer ? line.writers : line.readers) += 1;
    line.reliability.insert(std::string(endpoint.writer ? "w:" : "r:") +
                            (endpoint.reliable ? "RELIABLE" : "BEST_EFFORT"));
    line.durability.insert(std::string(endpoint.writer ? "w:" : "r:") + endpoint.durability);
  }
  fmt::print("topics on domain {} ({}):\n", dds.domain_id, topics.size());
  fmt::print("  {:<28} {:<26} {:>3} {:>3}  {:<28} {}\n", "topic", "type", "w", "r", "reliability",
             "durability");
  for (const auto& [name, line] : topics) {
    const Topic* spec = topics::FindTopic(name);
    std::string type = fmt::format("{}", fmt::join(line.types, "|"));
    std::string mark;
    if (spec == nullptr) {
      mark = "  (foreign)";
    } else if (line.types.size() != 1 || *line.types.begin() != spec->type) {
      mark = fmt::format("  (type mismatch: kneecosim uses {})", spec->type);
    }
    fmt::print("  {:<28} {:<26} {:>3} {:>3}  {:<28} {}{}\n", name, type, line.writers, line.readers,
               fmt::format("{}", fmt::join(line.reliability, " ")),
               fmt::format("{}", fmt::join(line.durability, " ")), mark);
  }
  return 0;
}

// ---- echo

int RunEcho(const DdsOptions& dds, const EchoOptions& options) {
  ValidateTopic(options.topic);
  const Topic& spec = *topics::FindTopic(options.topic);
  std::mutex mutex;
  std::condition_variable changed;
  StopSignal stop(mutex, changed);
  std::int64_t printed = 0, foreign = 0;
  bool header_printed = false;
  observe::Observer observer(dds, false);
  observer.Read(spec, !spec.per_step, [&](const Topic&, Decoded&& decoded, const std::string&) {
    std::lock_guard lock(mutex);
    if (options.count > 0 && printed >= options.count) return;
    if (!dds.run_id.empty() && decoded.run_id != dds.run_id) {
      ++foreign;
      return;
    }
    for (const Row& row : decoded.rows) {
      switch (options.format) {
        case EchoFormat::kText:
          PrintLine(FormatText(row));
          break;
        case EchoFormat::kJson:
          PrintLine(FormatJson(row));
          break;
        case EchoFormat::kCsv:
          if (!header_printed) PrintLine(FormatCsvHeader(row));
          header_printed = true;
          PrintLine(FormatCsv(row));
          break;
      }
    }
    ++printed;
    changed.notify_all();
  });
  fmt::print(stderr, "echo: listening on {} ({}{})\n", options.topic, Describe(dds),
             dds.run_id.empty() ? "" : ", run " + dds.run_id);
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(options.timeout_s));
  std::unique_lock lock(mutex);
  while (!stop.stopped && (options.count == 0 || printed < options.count)) {
    if (options.timeout_s > 0 && Clock::now() >= deadline) {
      fmt::print(stderr, "echo: timeout after {} s: {} of {} samples on {}\n", options.timeout_s,
                 printed, options.count, options.topic);
      return 1;
    }
    changed.wait_for(lock, kPollPeriod);
  }
  return 0;
}

// ---- hz

int RunHz(const DdsOptions& dds, const HzOptions& options) {
  ValidateTopic(options.topic);
  if (!(options.window_s > 0)) {
    throw ConfigError(fmt::format("--window {}: must be > 0 seconds", options.window_s));
  }
  const Topic& spec = *topics::FindTopic(options.topic);
  std::mutex mutex;
  std::condition_variable changed;
  StopSignal stop(mutex, changed);
  std::deque<Clock::time_point> arrivals;
  std::int64_t total = 0;
  const auto window =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.window_s));
  observe::Observer observer(dds, false);
  observer.Read(spec, !spec.per_step, [&](const Topic&, Decoded&& decoded, const std::string&) {
    if (!dds.run_id.empty() && decoded.run_id != dds.run_id) return;
    const auto now = Clock::now();
    std::lock_guard lock(mutex);
    arrivals.push_back(now);
    ++total;
  });
  fmt::print(stderr, "hz: listening on {} ({}), window {} s\n", options.topic, Describe(dds),
             options.window_s);
  std::unique_lock lock(mutex);
  auto next_print = Clock::now() + window;
  // --timeout: the --count windows (without --count: a first sample) must come by then.
  const auto deadline = options.timeout_s > 0
                            ? Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                                 std::chrono::duration<double>(options.timeout_s))
                            : Clock::time_point::max();
  std::int64_t windows = 0;
  while (!stop.stopped && (options.count == 0 || windows < options.count)) {
    const bool deadline_applies = options.count > 0 || total == 0;
    if (deadline_applies && Clock::now() >= deadline) {
      fmt::print(
          stderr, "hz: timeout after {} s: {} samples on {}{}\n", options.timeout_s, total,
          options.topic,
          options.count > 0 ? fmt::format(", {} of {} windows", windows, options.count) : "");
      return 1;
    }
    const auto wake = deadline_applies ? std::min(next_print, deadline) : next_print;
    if (!changed.wait_until(lock, wake, [&] { return stop.stopped; })) {
      const auto now = Clock::now();
      if (now < next_print) continue;  // the deadline, checked above
      next_print = now + window;
      if (total == 0) continue;  // windows count from the first sample (discovery takes time)
      ++windows;
      while (!arrivals.empty() && arrivals.front() < now - window) arrivals.pop_front();
      if (arrivals.size() < 2) {
        fmt::print("{}: no messages in the last {} s ({} in all)\n", options.topic,
                   options.window_s, total);
        std::fflush(stdout);
        continue;
      }
      double sum = 0, sum_sq = 0, min = INFINITY, max = 0;
      for (std::size_t i = 1; i < arrivals.size(); ++i) {
        const double dt = std::chrono::duration<double>(arrivals[i] - arrivals[i - 1]).count();
        sum += dt;
        sum_sq += dt * dt;
        min = std::min(min, dt);
        max = std::max(max, dt);
      }
      const double n = static_cast<double>(arrivals.size() - 1);
      const double mean = sum / n;
      const double std_dev = std::sqrt(std::max(0.0, sum_sq / n - mean * mean));
      fmt::print(
          "{}: rate {:.1f} Hz  interval min {:.3f} ms  max {:.3f} ms  mean {:.3f} ms  std {:.3f} "
          "ms  ({} samples in {} s)\n",
          options.topic, 1.0 / mean, min * 1e3, max * 1e3, mean * 1e3, std_dev * 1e3,
          arrivals.size(), options.window_s);
      std::fflush(stdout);
    }
  }
  return 0;
}

// ---- record

namespace {

/// One topic's output file, opened at its first row.
struct TopicFile {
  std::filesystem::path path;
  std::ofstream stream;
  std::int64_t samples = 0, rows = 0;
  std::int64_t first_step = 0, last_step = 0;
};

}  // namespace

int RunRecord(const DdsOptions& dds, const RecordOptions& options) {
  namespace fs = std::filesystem;
  std::error_code error;
  if (fs::exists(options.out, error)) {
    throw ConfigError(
        fmt::format("--out {}: already exists; record writes a new folder", options.out.string()));
  }
  if (!fs::create_directories(options.out, error)) {
    throw ConfigError(
        fmt::format("--out {}: cannot create it ({})", options.out.string(), error.message()));
  }
  std::mutex mutex;
  std::condition_variable changed;
  StopSignal stop(mutex, changed);
  std::map<std::string, TopicFile> files;
  std::set<std::string> run_ids_seen;
  std::string run_id = dds.run_id;  // "" until the first sample picks the run
  std::int64_t foreign = 0;
  std::map<std::string, std::int64_t> done_step, recorded_step;  // by role
  std::optional<std::string> abort_reason;
  const char* extension = options.format == RecordFormat::kCsv ? ".csv" : ".jsonl";

  const auto on_sample = [&](const Topic& spec, Decoded&& decoded, const std::string&) {
    std::lock_guard lock(mutex);
    if (!decoded.run_id.empty()) run_ids_seen.insert(decoded.run_id);
    if (run_id.empty() && !decoded.run_id.empty()) run_id = decoded.run_id;
    if (decoded.run_id != run_id) {
      ++foreign;
      return;
    }
    TopicFile& file = files[spec.name];
    if (!file.stream.is_open()) {
      file.path = options.out / (TopicFileStem(spec.name) + extension);
      file.stream.open(file.path);
      if (options.format == RecordFormat::kCsv && !decoded.rows.empty()) {
        file.stream << FormatCsvHeader(decoded.rows.front()) << '\n';
      }
    }
    if (file.samples == 0) file.first_step = decoded.step;
    ++file.samples;
    file.last_step = decoded.step;
    for (const Row& row : decoded.rows) {
      file.stream << (options.format == RecordFormat::kCsv ? FormatCsv(row) : FormatJson(row))
                  << '\n';
      ++file.rows;
    }
    if (IsStateTopic(spec)) {
      recorded_step[decoded.role] = std::max(recorded_step[decoded.role], decoded.step);
    } else if (spec.id == topics::TopicId::kDone) {
      done_step[decoded.role] = decoded.step;
    } else if (spec.id == topics::TopicId::kAbort && !abort_reason) {
      abort_reason =
          fmt::format("aborted by {}: {}", decoded.role, decoded.rows.front().back().Text());
    }
    changed.notify_all();
  };

  observe::Observer observer(dds, false);
  for (const Topic& spec : topics::kTopics) {
    // The waveforms are the record: read RELIABLE, every one of them.
    observer.Read(spec, true, on_sample);
  }
  fmt::print(stderr, "record: listening ({}{}), writing {}\n", Describe(dds),
             dds.run_id.empty() ? "" : ", run " + dds.run_id, options.out.string());

  // Finished once every role's done is in and its record topic has reached that step (done and
  // the last batch travel on different topics: either may arrive first).
  const auto finished = [&] {
    if (done_step.size() < kAllRoles.size()) return false;
    for (const auto& [role, step] : done_step) {
      const auto it = recorded_step.find(role);
      if (it == recorded_step.end() || it->second < step) return false;
    }
    return true;
  };
  constexpr std::chrono::seconds kLastBatchGrace{5};
  const auto start = Clock::now();
  std::optional<Clock::time_point> all_done_at;
  std::string stopped_by;
  auto last_flush = Clock::now();
  {
    std::unique_lock lock(mutex);
    while (true) {
      if (stop.stopped) {
        stopped_by = "signal";
        break;
      }
      if (abort_reason) {
        stopped_by = "abort";
        break;
      }
      if (finished()) {
        stopped_by = "done";
        break;
      }
      if (done_step.size() == kAllRoles.size()) {
        if (!all_done_at) all_done_at = Clock::now();
        if (Clock::now() - *all_done_at > kLastBatchGrace) {
          stopped_by = "done (last record batch missing)";
          break;
        }
      }
      if (options.timeout_s > 0 &&
          Clock::now() - start > std::chrono::duration<double>(options.timeout_s)) {
        stopped_by = "timeout";
        break;
      }
      changed.wait_for(lock, kPollPeriod);
      if (Clock::now() - last_flush > std::chrono::milliseconds(500)) {
        for (auto& [name, file] : files) file.stream.flush();
        last_flush = Clock::now();
      }
    }
  }
  observer.StopReading();  // no callback writes after this
  std::lock_guard lock(mutex);
  if (files.empty()) {
    // No sample of any run came: the folder this command created stays empty, so it goes (no
    // half-made record to mistake for one).
    fs::remove(options.out, error);
    fmt::print(stderr, "record: no sample of {} came ({}); nothing written, {} not created\n",
               run_id.empty() ? std::string("any run") : "run " + run_id,
               stopped_by == "timeout" ? fmt::format("--timeout {} s", options.timeout_s)
                                       : "stopped by " + stopped_by,
               options.out.string());
    return stopped_by == "signal" ? 0 : 1;
  }
  nlohmann::ordered_json summary;
  summary["domain"] = dds.domain_id;
  summary["dds_transport"] = DdsTransportName(dds.transport);
  summary["run_id"] = run_id;
  summary["run_ids_seen"] = run_ids_seen;
  summary["foreign_samples_ignored"] = foreign;
  summary["reliable_state"] = options.reliable_state;
  summary["stopped_by"] = stopped_by;
  if (abort_reason) summary["abort"] = *abort_reason;
  summary["topics"] = nlohmann::ordered_json::object();
  for (auto& [name, file] : files) {
    file.stream.close();
    summary["topics"][name] = {{"file", file.path.filename().string()},
                               {"samples", file.samples},
                               {"rows", file.rows},
                               {"first_step", file.first_step},
                               {"last_step", file.last_step}};
  }
  std::ofstream(options.out / "record.json")
      << summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
  fmt::print(stderr, "record: {} topics of run {} in {} (stopped by {})\n", files.size(),
             run_id.empty() ? "(none seen)" : run_id, options.out.string(), stopped_by);
  return stopped_by == "done" || stopped_by == "signal" ? 0 : 1;
}

}  // namespace kneecosim::inspect
