#include "runtime/inprocess_bus.h"

#include <fmt/format.h>

#include <algorithm>

#include "model/errors.h"

namespace kneecosim {

/// What a participant's loop sees of the bus: its inbox, the grant and a rollback.
class InProcessBus::Endpoint final : public ParticipantEndpoint {
 public:
  Endpoint(InProcessBus& bus, Role role, std::vector<Role> heard)
      : bus_(bus), role_(role), heard_(std::move(heard)) {}

  Role role() const { return role_; }
  bool Hears(Role role) const {
    return std::find(heard_.begin(), heard_.end(), role) != heard_.end();
  }
  /// Something to take: AwaitChange returns at once.
  bool HasChange() const { return restart_ || !inbox_.empty() || grant_ != seen_grant_; }

  void Publish(const Waveform& waveform) override { bus_.Deliver(*this, waveform); }

  /// The bus calls it only when HasChange(): on one thread, a wait could never end, so a call
  /// with nothing to take is a stall, and says what the participant waits for.
  EndpointChange AwaitChange(
      WaveformStore& store,
      const std::function<std::string(std::int64_t granted)>& waiting) override {
    if (restart_) {
      // What the inbox holds was published after the rollback (the bus rolls back before its
      // first grant only, a resumed run): it is taken by the next call, after the Reset.
      EndpointChange change{grant_, std::move(restart_)};
      restart_.reset();
      seen_grant_ = grant_;
      return change;
    }
    if (!HasChange()) {
      throw ProtocolError(fmt::format("{} waits for {}", RoleName(role_), waiting(seen_grant_)));
    }
    for (const Waveform& waveform : inbox_) store.Insert(waveform);
    inbox_.clear();
    seen_grant_ = grant_;
    return {seen_grant_, std::nullopt};
  }

  void Deliver(const Waveform& waveform) { inbox_.push_back(waveform); }
  /// The grant the participant's loop last took.
  std::int64_t seen_grant() const { return seen_grant_; }
  void SetGrant(std::int64_t until_step) { grant_ = until_step; }
  void SetRestart(const RestartPoint& point) { restart_ = point; }

 private:
  InProcessBus& bus_;
  const Role role_;
  const std::vector<Role> heard_;
  std::vector<Waveform> inbox_;
  std::optional<RestartPoint> restart_;
  std::int64_t grant_ = -2;  ///< none yet
  std::int64_t seen_grant_ = -2;
};

InProcessBus::InProcessBus(const Scenario& scenario,
                           std::vector<std::unique_ptr<Participant>> participants)
    : scenario_(scenario), plan_(scenario), participants_(std::move(participants)) {
  for (const auto& participant : participants_) {
    const Role role = participant->role();
    endpoints_.push_back(std::make_unique<Endpoint>(*this, role, plan_.HeardRoles(role)));
    loops_.push_back(std::make_unique<ParticipantLoop>(*participant, scenario_));
  }
}

InProcessBus::~InProcessBus() = default;

void InProcessBus::Deliver(const Endpoint& from, const Waveform& waveform) {
  for (const auto& endpoint : endpoints_) {
    if (endpoint.get() != &from && endpoint->Hears(waveform.role)) endpoint->Deliver(waveform);
  }
  const std::int64_t last = waveform.points.empty() ? -1 : StepOf(waveform.points.back());
  auto& latest = latest_step_[static_cast<std::size_t>(waveform.role)];
  latest = std::max(latest, last);
  outbox_.push_back(waveform);
}

void InProcessBus::Grant(std::int64_t until_step) {
  for (const auto& endpoint : endpoints_) endpoint->SetGrant(until_step);
}

void InProcessBus::Rollback(const RestartPoint& point) {
  for (const auto& endpoint : endpoints_) endpoint->SetRestart(point);
}

bool InProcessBus::Turn() {
  bool turned = false;
  for (std::size_t i = 0; i < loops_.size(); ++i) {
    Endpoint& endpoint = *endpoints_[i];
    ParticipantLoop& loop = *loops_[i];
    if (loop.finished() || !endpoint.HasChange()) continue;
    // RunParticipant's body: the change, then what it allows.
    const EndpointChange change = endpoint.AwaitChange(
        loop.store(), [&loop](std::int64_t granted) { return loop.Waiting(granted); });
    for (const Waveform& waveform : loop.Take(change)) endpoint.Publish(waveform);
    turned = true;
  }
  return turned;
}

EndpointWake InProcessBus::Await(std::vector<Waveform>& arrived,
                                 std::chrono::steady_clock::time_point, std::int64_t wake_row) {
  const auto all_in = [&] {
    return std::all_of(latest_step_.begin(), latest_step_.end(),
                       [&](std::int64_t step) { return step >= wake_row; });
  };
  // The orchestrator regrants no sooner than every role's samples of wake_row are in.
  while (!(all_in() && !outbox_.empty()) && Turn()) {
  }
  if (outbox_.empty()) return EndpointWake::kIdle;
  arrived.swap(outbox_);
  outbox_.clear();
  return EndpointWake::kChanged;
}

void InProcessBus::Replace(std::vector<Role> lost, const RecorderCheckpoint*, std::int64_t) {
  throw ProtocolError(fmt::format("in-process run: {} lost", RoleName(lost.front())));
}

std::string InProcessBus::Waiting() const {
  std::vector<std::string> waiting;
  for (std::size_t i = 0; i < loops_.size(); ++i) {
    if (loops_[i]->finished()) continue;
    waiting.push_back(fmt::format("{} waits for {}", RoleName(endpoints_[i]->role()),
                                  loops_[i]->Waiting(endpoints_[i]->seen_grant())));
  }
  return fmt::format("{}", fmt::join(waiting, "; "));
}

void InProcessBus::Finish() {
  while (Turn()) {
  }
}

}  // namespace kneecosim
