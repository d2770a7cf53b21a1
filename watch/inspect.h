#pragma once
/// @file
/// Watching a running co-simulation from the outside, as `ros2 topic` does for ROS 2: `kneecosim
/// topics | echo | hz | record` (docs/inspection.md). Every command runs one *passive* DDS
/// participant, named "kneecosim-observer": it never writes on a protocol topic (so the
/// orchestrator, which counts announces, never takes it for a participant), and its readers are
/// BEST_EFFORT on the per-step state and record topics, so that no writer ever waits for it.
/// `record` alone reads the batched record topics RELIABLE (it must see every step; one sample
/// per 32 steps, measured cost in docs/inspection.md). No Fast DDS types here.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "dds/dds_options.h"

namespace kneecosim::inspect {

/// The project's topics (dds/topics.h, docs/protocol.md#topics-types-qos), in table order.
std::vector<std::string> ProjectTopicNames();

/// Throws ConfigError naming `topic` and listing the valid topics unless it is one of them.
void ValidateTopic(const std::string& topic);

/// `kneecosim topics`: listens to discovery for `discovery_s` seconds, then prints the
/// participants (role, host, pid, run id) and every topic on the domain (type, writers, readers,
/// reliability, durability; topics that are not kneecosim's are marked "foreign"). Returns the
/// exit status.
int RunTopics(const DdsOptions& dds, double discovery_s);

/// How `echo` prints a sample.
enum class EchoFormat {
  kText,  ///< name=value pairs
  kJson,  ///< one JSON object per line
  kCsv,   ///< a header line, then one CSV line per sample
};
/// "text", "json", "csv"; ConfigError naming the valid choices otherwise.
EchoFormat ParseEchoFormat(const std::string& name);

/// What `kneecosim echo` is told.
struct EchoOptions {
  std::string topic;
  EchoFormat format = EchoFormat::kText;
  std::int64_t count = 0;  ///< stop after this many samples; 0: until SIGINT
  double timeout_s = 0;    ///< give up (exit 1) after this long without enough samples; 0: never
};

/// `kneecosim echo`: prints every sample of `options.topic` (of run `dds.run_id` if not empty)
/// as it arrives, one line per sample; a record batch prints one line per step it holds.
int RunEcho(const DdsOptions& dds, const EchoOptions& options);

/// What `kneecosim hz` is told.
struct HzOptions {
  std::string topic;
  double window_s = 1.0;   ///< moving window, and the print period
  std::int64_t count = 0;  ///< stop after this many windows; 0: until SIGINT
  /// Give up (exit 1) if the `count` windows (without count: a first sample) have not come
  /// within this long; 0: never.
  double timeout_s = 0;
};

/// `kneecosim hz`: once per window (counted from the first sample), the sample rate over the last
/// `window_s` seconds and the min / max / mean / standard deviation of the inter-arrival times in
/// it.
int RunHz(const DdsOptions& dds, const HzOptions& options);

/// How `record` writes a topic.
enum class RecordFormat {
  kCsv,    ///< <topic with '/' -> '_'>.csv, a header line then one line per row
  kJsonl,  ///< <topic with '/' -> '_'>.jsonl, one JSON object per row
};
/// "csv", "jsonl"; ConfigError naming the valid choices otherwise.
RecordFormat ParseRecordFormat(const std::string& name);

/// What `kneecosim record` is told.
struct RecordOptions {
  std::filesystem::path out;  ///< must not exist
  RecordFormat format = RecordFormat::kCsv;
  /// Also read the per-step state topics RELIABLE (every state sample recorded, at a cost to the
  /// lockstep); by default they are BEST_EFFORT and the record topics carry every step.
  bool reliable_state = false;
  double timeout_s = 0;  ///< stop (exit 1) if no run finished within this long; 0: never
};

/// `kneecosim record`: writes every topic of one run (`dds.run_id`, or the first run seen) to
/// files in `options.out` until the run's done (every role) or abort is seen, or SIGINT; then
/// writes record.json (samples and rows per topic, the run ids seen, why it stopped).
int RunRecord(const DdsOptions& dds, const RecordOptions& options);

}  // namespace kneecosim::inspect
