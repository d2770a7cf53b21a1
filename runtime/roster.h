#pragma once
/// @file
/// Who is in a run, written once for every transport (docs/design.md, "One orchestrator"): one
/// process per role, of this protocol and build; a second process of a role is refused (before
/// the run starts, that fails the run); a lost participant is replaced within the run's restart
/// budget. The transport turns a process's announce into a RosterCandidate and carries the
/// answer back; every decision is here.

#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include "runtime/messages.h"

namespace kneecosim {

/// A participant that joined the run.
struct JoinedParticipant {
  Role role;
  std::string host;
  std::int64_t pid;
};

/// "host pid 12".
std::string DescribeProcess(const std::string& host, std::int64_t pid);

/// A process that asks to take a role.
struct RosterCandidate {
  Role role;
  std::string host;
  std::int64_t pid;
  std::uint32_t protocol_version;
  std::string build_id;
};

/// Where the run is: before stepping, stepping, or replacing lost participants.
enum class RosterPhase { kJoining, kStepping, kRejoining };

/// The answer to a candidate.
struct RosterAnswer {
  enum class Kind {
    kAccepted,       ///< it takes the role (now in joined())
    kAcceptedAgain,  ///< it had the role already: its resend crossed the acknowledgement
    kRefused,        ///< told `reason`; while joining the run does not start (`failure`)
    kNotYet,         ///< not answered yet: maybe the replacement of a process not yet seen lost
  };
  Kind kind = Kind::kRefused;
  std::string reason;
  /// Refused while joining: the run fails with this (empty otherwise).
  std::string failure;
};

class Roster {
 public:
  /// `restarts`: how many lost participants the run may replace (0: a loss fails the run).
  /// `replacement_grace`: how long a second process of a role goes unanswered during the run
  /// (a restarted participant can announce before its predecessor is seen lost).
  Roster(std::string run_id, std::uint32_t protocol_version, std::string build_id, int restarts,
         std::chrono::milliseconds replacement_grace);

  /// Decides on `candidate` at `now`; an accepted one is in joined() from then on.
  RosterAnswer Answer(const RosterCandidate& candidate, RosterPhase phase,
                      std::chrono::steady_clock::time_point now);

  /// `role`'s participant was lost (`loss` says how): it leaves the roster, at the cost of one
  /// restart. Throws ProtocolError when the restarts are used up. Returns who it was.
  JoinedParticipant Lose(Role role, const std::string& loss);
  /// A lost participant that was only silent is back before a replacement came: it takes its
  /// own place again.
  void TakeBack(const JoinedParticipant& participant);

  const std::map<Role, JoinedParticipant>& joined() const { return joined_; }
  /// The roles nobody has taken, in role order.
  std::vector<Role> Missing() const;
  int restarts() const { return restarts_; }
  int restarts_used() const { return restarts_used_; }

 private:
  const std::string run_id_;
  const std::uint32_t protocol_version_;
  const std::string build_id_;
  const int restarts_;
  const std::chrono::milliseconds replacement_grace_;
  std::map<Role, JoinedParticipant> joined_;
  int restarts_used_ = 0;
  /// When each process announcing a role already taken was first heard.
  std::map<std::tuple<Role, std::string, std::int64_t>, std::chrono::steady_clock::time_point>
      first_heard_;
};

}  // namespace kneecosim
