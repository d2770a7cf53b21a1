#pragma once
/// @file
/// A run folder's `checkpoint` file (docs/faults.md): the newest restart point the orchestrator
/// passed, with what `kneecosim resume` needs to go on from it (the scenario and its hash, the
/// build, the transport) and where trajectory.csv.partial ends at that point. JSON, so a user
/// can read it; doubles round-trip exactly. It is written atomically (a temporary file, fsync,
/// rename), after the rows up to its step were flushed, so a crash at any moment leaves either
/// the previous checkpoint or the new one, never a torn one.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "orchestrator/run_kind.h"
#include "runtime/window_driver.h"

namespace kneecosim {

inline constexpr const char* kCheckpointFileName = "checkpoint";
inline constexpr int kCheckpointFormat = 1;

struct CheckpointFile {
  std::string build_id;
  std::string run_id;
  std::string scenario_file;
  std::vector<std::string> overrides;
  std::string scenario_hash;
  RunMode mode = RunMode::kCosim;
  RunTransport transport = RunTransport::kInProcess;
  nlohmann::ordered_json dds = nlohmann::ordered_json::object();  ///< domain, transport, ...
  RecorderCheckpoint checkpoint;
  std::uint64_t trajectory_bytes = 0;  ///< trajectory.csv.partial's size up to row point.step
  double loop_wall_time_s = 0.0;       ///< stepping time spent to get there
  nlohmann::ordered_json restarts = nlohmann::ordered_json::array();  ///< as in run.json
  nlohmann::ordered_json resumes = nlohmann::ordered_json::array();   ///< as in run.json
  std::string written_at;
};

std::string CheckpointToJson(const CheckpointFile& file);
/// Throws ConfigError naming `source` and what is wrong.
CheckpointFile CheckpointFromJson(const std::string& text, const std::string& source);

/// Writes folder/checkpoint atomically (checkpoint.partial, fsync, rename). Test hook:
/// KNEECOSIM_TEST_KILL_IN_CHECKPOINT=N makes this process SIGKILL itself after writing half of
/// the N-th file it writes.
void WriteCheckpoint(const std::filesystem::path& folder, const CheckpointFile& file);
/// folder/checkpoint, or nullopt if there is none. Throws ConfigError if it cannot be read.
std::optional<CheckpointFile> ReadCheckpoint(const std::filesystem::path& folder);
/// Removes folder/checkpoint (a completed run has no use for it).
void RemoveCheckpoint(const std::filesystem::path& folder);

/// When to write the newest checkpoint to the file: every restart point is kept in memory (a
/// participant's restart rolls back to it), the file is rewritten at most every `interval`.
class CheckpointPolicy {
 public:
  /// The first file is due `interval_s` after construction (the start of the stepping).
  explicit CheckpointPolicy(double interval_s)
      : interval_(interval_s), last_(std::chrono::steady_clock::now()) {}
  /// True if a checkpoint passed now should go to the file.
  bool Due();
  /// Checkpoints written and the time they took, for run.json.
  void Written(double seconds) {
    ++written_;
    seconds_ += seconds;
  }
  std::int64_t written() const { return written_; }
  double seconds() const { return seconds_; }

 private:
  double interval_;
  std::chrono::steady_clock::time_point last_;
  std::int64_t written_ = 0;
  double seconds_ = 0.0;
};

}  // namespace kneecosim
