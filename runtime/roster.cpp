#include "runtime/roster.h"

#include <fmt/format.h>

#include "model/errors.h"

namespace kneecosim {

std::string DescribeProcess(const std::string& host, std::int64_t pid) {
  return fmt::format("{} pid {}", host, pid);
}

Roster::Roster(std::string run_id, std::uint32_t protocol_version, std::string build_id,
               int restarts, std::chrono::milliseconds replacement_grace)
    : run_id_(std::move(run_id)),
      protocol_version_(protocol_version),
      build_id_(std::move(build_id)),
      restarts_(restarts),
      replacement_grace_(replacement_grace) {}

RosterAnswer Roster::Answer(const RosterCandidate& c, RosterPhase phase,
                            std::chrono::steady_clock::time_point now) {
  using Kind = RosterAnswer::Kind;
  const bool joining = phase == RosterPhase::kJoining;
  if (c.protocol_version != protocol_version_ || c.build_id != build_id_) {
    const std::string reason = fmt::format(
        "{} ({}) speaks protocol {} (build {}), the orchestrator of run {} protocol {} (build {})",
        RoleName(c.role), DescribeProcess(c.host, c.pid), c.protocol_version, c.build_id, run_id_,
        protocol_version_, build_id_);
    return {Kind::kRefused, reason, joining ? reason : ""};
  }
  const auto it = joined_.find(c.role);
  if (it == joined_.end() && (joining || phase == RosterPhase::kRejoining)) {
    joined_.emplace(c.role, JoinedParticipant{c.role, c.host, c.pid});
    return {Kind::kAccepted, "", ""};
  }
  if (it != joined_.end() && it->second.host == c.host && it->second.pid == c.pid) {
    return {Kind::kAcceptedAgain, "", ""};
  }
  const std::string first =
      it == joined_.end() ? "none" : DescribeProcess(it->second.host, it->second.pid);
  const std::string reason =
      fmt::format("two {} participants for run {}: {} and {}; exactly one per role",
                  RoleName(c.role), run_id_, first, DescribeProcess(c.host, c.pid));
  if (joining) return {Kind::kRefused, reason, reason + "; the run does not start"};
  const auto heard = first_heard_.try_emplace({c.role, c.host, c.pid}, now).first->second;
  if (restarts_ > 0 && now < heard + replacement_grace_) {
    // Maybe the replacement of a participant that died a moment ago, before its loss was seen:
    // not answered yet; it announces again and is taken once the loss is seen.
    return {Kind::kNotYet, "", ""};
  }
  return {Kind::kRefused, reason + "; the run goes on with the first", ""};
}

JoinedParticipant Roster::Lose(Role role, const std::string& loss) {
  if (restarts_used_ >= restarts_) {
    throw ProtocolError(
        fmt::format("{}; it was not replaced: {} of {} restarts used (--restarts); run {} stopped",
                    loss, restarts_used_, restarts_, run_id_));
  }
  ++restarts_used_;
  const JoinedParticipant before = joined_.at(role);
  joined_.erase(role);
  return before;
}

void Roster::TakeBack(const JoinedParticipant& participant) {
  joined_.emplace(participant.role, participant);
}

std::vector<Role> Roster::Missing() const {
  std::vector<Role> missing;
  for (const Role role : kAllRoles) {
    if (!joined_.contains(role)) missing.push_back(role);
  }
  return missing;
}

}  // namespace kneecosim
