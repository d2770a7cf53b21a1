#pragma once
/// @file
/// One participant (left leg, right leg or crank) in its own process over DDS. The protocol
/// (docs/protocol.md#protocol): announce (resent until acknowledged) -> receive the durable run
/// configuration
/// -> match every reader and writer -> ready (resent until the first grant) -> RunParticipant
/// with a DDS endpoint (data-driven: a step is taken as soon as its inputs are in and the grant
/// covers it) -> done. Any failure publishes an abort naming the reason.

#include <functional>
#include <memory>
#include <string>

#include "dds/dds_options.h"
#include "runtime/participant.h"

namespace kneecosim {

/// Builds the participant of the node's role from the scenario received over DDS.
using ParticipantFactory = std::function<std::unique_ptr<Participant>(const Scenario& scenario)>;

/// What a participant process reports when its run ended well.
struct ParticipantRunSummary {
  std::string run_id;
  std::int64_t steps = 0;
  std::int64_t foreign_samples = 0;         ///< samples of other runs ignored
  std::int64_t unknown_writer_samples = 0;  ///< state samples of this run from a non-roster writer
};

/// A participant process's DDS side. Creating it creates the DDS entities (and their threads).
class DdsParticipantNode {
 public:
  DdsParticipantNode(Role role, const DdsOptions& options);
  ~DdsParticipantNode();
  DdsParticipantNode(const DdsParticipantNode&) = delete;
  DdsParticipantNode& operator=(const DdsParticipantNode&) = delete;

  /// The whole run: returns when this participant has published its last step and every reader
  /// has acknowledged it. Throws ProtocolError (timeout naming what is missing, refusal, abort,
  /// lost orchestrator, stop request), or the participant's own errors; in every case an abort
  /// naming the reason has been published first.
  ParticipantRunSummary Run(const ParticipantFactory& factory);

  /// Thread-safe: makes the current (or next) wait throw ProtocolError(reason).
  void RequestStop(const std::string& reason);

  /// Test hook (before Run): announce another protocol version and build id than this build's,
  /// so that the orchestrator's refusal can be tested with the real executables.
  void SetIdentityForTest(std::uint32_t protocol_version, const std::string& build_id);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace kneecosim
