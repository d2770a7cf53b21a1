#pragma once
/// @file
/// The one topic table of the wire protocol (docs/protocol.md, "Topics"): every topic's name,
/// IDL type, QoS, who writes it and who reads it. The nodes create their writers and readers
/// from it (a process that opens an endpoint the table does not give it fails at once), the
/// watch tools and the dashboard read what it lists, and DDS Security's permissions are
/// generated from it (security/security.h). No Fast DDS type here: plain values only.

#include <array>
#include <cstdint>
#include <string_view>

namespace kneecosim::topics {

/// The kinds of process on a kneecosim domain, as a set: bit i is kProcessNames[i] (the DDS
/// Security identities are the same, in the same order).
using ProcessSet = std::uint32_t;
inline constexpr ProcessSet kNobody = 0;
inline constexpr ProcessSet kLeftLeg = 1u << 0;
inline constexpr ProcessSet kRightLeg = 1u << 1;
inline constexpr ProcessSet kCrank = 1u << 2;
inline constexpr ProcessSet kOrchestrator = 1u << 3;
/// The watch tools and the dashboard: they read every topic and write none.
inline constexpr ProcessSet kObserver = 1u << 4;
inline constexpr ProcessSet kParticipants = kLeftLeg | kRightLeg | kCrank;
inline constexpr ProcessSet kRunProcesses = kParticipants | kOrchestrator;
inline constexpr std::array<std::string_view, 5> kProcessNames{"left_leg", "right_leg", "crank",
                                                               "orchestrator", "observer"};

/// The QoS of one topic's writers and readers. Always RELIABLE (a passive observer's readers
/// of the per-step topics excepted).
struct EndpointQos {
  bool transient_local = false;  ///< else VOLATILE
  int keep_last_depth = 0;       ///< 0: KEEP_ALL
};

enum class TopicId : std::uint8_t {
  kConfig,
  kAnnounce,
  kAnnounceAck,
  kReady,
  kGrant,
  kLeftLegState,
  kRightLegState,
  kCrankState,
  kDone,
  kAbort,
  kRollback,
};

/// One row of the table.
struct Topic {
  TopicId id;
  const char* name;
  const char* type;  ///< the IDL type's name, as Fast DDS registers it
  EndpointQos qos;
  ProcessSet writers;
  ProcessSet readers;  ///< the observer reads every topic
  /// Per-step traffic (the waveforms): an observer reads it BEST_EFFORT unless asked otherwise,
  /// so that no writer ever waits for it.
  bool per_step;
  /// Opened in the run's own DDS partition (RunPartition), so that a process matches only the
  /// endpoints of its own run; the two handshake topics, by which a participant finds its run,
  /// are in the default partition. Observers read both.
  bool run_scoped;
  const char* what;  ///< one line for docs and `kneecosim topics`
};

/// The DDS partition of run `run_id`'s run-scoped topics.
inline constexpr std::string_view kRunPartitionPrefix = "kneecosim/run/";
/// What a participant that does not know its run yet opens its run-scoped endpoints in (it
/// moves them to its run's partition once acknowledged): no run's partition.
inline constexpr std::string_view kJoiningPartition = "kneecosim/joining";

/// State topics: every waveform must arrive, none overwritten (KEEP_ALL); volatile, because
/// nobody publishes state before every reader has matched.
inline constexpr EndpointQos kStateQos{false, 0};
/// Durable, only the latest counts: start order does not matter.
inline constexpr EndpointQos kLatestQos{true, 1};
/// Announce, ack, ready: resent until answered, so a lost one costs a resend period only.
inline constexpr EndpointQos kHandshakeQos{false, 16};
/// Every one delivered.
inline constexpr EndpointQos kEveryQos{false, 0};

inline constexpr std::array<Topic, 11> kTopics{{
    {TopicId::kConfig, "kneecosim/config", "kneecosim::RunConfigMsg", kLatestQos, kOrchestrator,
     kParticipants | kObserver, false, true, "the run's scenario, protocol and build (durable)"},
    {TopicId::kAnnounce, "kneecosim/announce", "kneecosim::AnnounceMsg", kHandshakeQos,
     kParticipants, kOrchestrator | kObserver, false, false, "a participant asks to take a role"},
    {TopicId::kAnnounceAck, "kneecosim/announce_ack", "kneecosim::AnnounceAckMsg", kHandshakeQos,
     kOrchestrator, kParticipants | kObserver, false, false,
     "accepted or refused, with the reason"},
    {TopicId::kReady, "kneecosim/ready", "kneecosim::ReadyMsg", kHandshakeQos, kParticipants,
     kOrchestrator | kObserver, false, true, "a participant has matched every endpoint"},
    {TopicId::kGrant, "kneecosim/grant", "kneecosim::StepGrantMsg", kLatestQos, kOrchestrator,
     kParticipants | kObserver, false, true, "steps that may be taken, the epoch and its roster"},
    {TopicId::kLeftLegState, "kneecosim/left_leg/state", "kneecosim::LegWaveformMsg", kStateQos,
     kLeftLeg, kRightLeg | kCrank | kOrchestrator | kObserver, true, true,
     "the left leg's waveforms (one sample per window and iteration)"},
    {TopicId::kRightLegState, "kneecosim/right_leg/state", "kneecosim::LegWaveformMsg", kStateQos,
     kRightLeg, kLeftLeg | kCrank | kOrchestrator | kObserver, true, true,
     "the right leg's waveforms"},
    {TopicId::kCrankState, "kneecosim/crank/state", "kneecosim::CrankWaveformMsg", kStateQos,
     kCrank, kLeftLeg | kRightLeg | kOrchestrator | kObserver, true, true, "the crank's waveforms"},
    {TopicId::kDone, "kneecosim/done", "kneecosim::StepDoneMsg", kLatestQos, kParticipants,
     kOrchestrator | kObserver, false, true, "a participant ended its loop (durable)"},
    {TopicId::kAbort, "kneecosim/abort", "kneecosim::AbortMsg", kEveryQos, kRunProcesses,
     kRunProcesses | kObserver, false, true, "the run is over: who and why"},
    {TopicId::kRollback, "kneecosim/rollback", "kneecosim::RollbackMsg", kLatestQos, kOrchestrator,
     kParticipants | kObserver, false, true,
     "every participant goes on from a restart point in a new epoch (durable)"},
}};

/// The row of `id`.
constexpr const Topic& TopicOf(TopicId id) { return kTopics[static_cast<std::size_t>(id)]; }
constexpr const char* TopicName(TopicId id) { return TopicOf(id).name; }

/// The row named `name`, or null.
constexpr const Topic* FindTopic(std::string_view name) {
  for (const Topic& topic : kTopics) {
    if (name == topic.name) return &topic;
  }
  return nullptr;
}

static_assert(
    [] {
      for (std::size_t i = 0; i < kTopics.size(); ++i) {
        if (static_cast<std::size_t>(kTopics[i].id) != i) return false;
      }
      return true;
    }(),
    "kTopics is in TopicId order");

}  // namespace kneecosim::topics
