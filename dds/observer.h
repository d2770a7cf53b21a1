#pragma once
/// @file
/// The one passive reader of a kneecosim domain, on which the watch tools (`kneecosim topics |
/// echo | hz | record`) and the dashboard are built (watch/). It joins as a participant named
/// "kneecosim-observer": it never writes on any topic (the orchestrator never takes it for a
/// participant), and reads the per-step state topics BEST_EFFORT unless asked otherwise, so
/// that no writer ever waits for it. Every sample is handed out decoded into named fields of
/// plain values, its topic's row of the table (dds/topics.h) with it. No Fast DDS type here.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "dds/dds_options.h"
#include "dds/topics.h"

namespace kneecosim::observe {

/// The participant name of every observer.
inline constexpr const char* kObserverName = "kneecosim-observer";

/// One field of a decoded sample: its IDL name and value.
struct Field {
  const char* name;
  std::variant<std::string, double, std::int64_t, bool> value;
  /// A string: quoted in JSON.
  bool quoted() const { return std::holds_alternative<std::string>(value); }
  /// The value as text; numbers "%.17g" (round-trip exact).
  std::string Text() const;
};
using Row = std::vector<Field>;

/// The value of field `name` of `row` (as a double for any number), or `fallback`.
double NumberOf(const Row& row, const char* name, double fallback = 0.0);
std::string TextOf(const Row& row, const char* name);
bool BooleanOf(const Row& row, const char* name);

/// A decoded sample: its run id, step and role (for filtering and for `record`'s stop rule),
/// and its rows: one, or one per point of a waveform, the IDL fields in IDL order (the crank's
/// arrays split by side).
struct Decoded {
  std::string run_id;
  std::int64_t step = 0;
  std::string role;  ///< "" if the type has none; the origin for an abort
  std::vector<Row> rows;
};

/// A remote DataWriter or DataReader, as discovery announced it.
struct DiscoveredEndpoint {
  bool writer = false;
  std::string participant;  ///< GUID prefix, as Fast DDS prints it
  std::string topic, type_name;
  bool reliable = false;
  std::string durability;  ///< "VOLATILE", "TRANSIENT_LOCAL", ...
};

/// A remote participant: its name and what it says about itself (host, pid, run_id, ...: its
/// user data and "kneecosim." properties).
struct DiscoveredParticipant {
  std::string name;
  std::map<std::string, std::string> identity;
};

/// Called from a DDS thread with each sample of `topic` and its writer's participant (GUID
/// prefix); it must not block on DDS.
using SampleHandler =
    std::function<void(const topics::Topic& topic, Decoded&& sample, const std::string& writer)>;
/// Called from a DDS thread when a writer of `topic` of participant `writer` is matched (+1) or
/// unmatched (-1: it left, or was silent for its lease).
using MatchHandler =
    std::function<void(const topics::Topic& topic, const std::string& writer, int change)>;

class Observer {
 public:
  /// Joins `dds.domain_id` (and, with `discovery`, records every participant and endpoint
  /// discovery reports from the start). Throws ProtocolError if the participant cannot be made.
  Observer(const DdsOptions& dds, bool discovery);
  /// Deletes the readers first: no handler runs after it.
  ~Observer();
  Observer(const Observer&) = delete;
  Observer& operator=(const Observer&) = delete;

  /// Reads `topic` from now on: RELIABLE (and the table's durability) if `reliable`, else
  /// BEST_EFFORT and VOLATILE; never data-sharing (a best-effort data-sharing reader of a
  /// KEEP_ALL writer was seen to fill the writer's history).
  void Read(const topics::Topic& topic, bool reliable, SampleHandler on_sample,
            MatchHandler on_match = {});
  /// Deletes every reader: no handler runs after it returns.
  void StopReading();

  /// What discovery reported so far (with `discovery` only), by GUID prefix; this observer's
  /// own participant is left out.
  std::map<std::string, DiscoveredParticipant> Participants() const;
  std::vector<DiscoveredEndpoint> Endpoints() const;
  /// The IPv4 unicast addresses a kneecosim process announced (empty if unknown).
  std::vector<std::string> RemoteAddresses(const std::string& host, std::int64_t pid) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kneecosim::observe
